"""The paper's procedures, run through the loop on the twin (or a hardware backend)."""
