"""The shipped fidelity card holds: every entry measured anew on the twin gives the card's
value (`benchmarks/run.py fidelity-card`; about 10 s)."""

import pytest

from vivrig.experiments import fidelity_card as fc


def test_the_shipped_card_is_what_the_twin_gives_now(tmp_path):
    now = fc.measure(tmp_path)
    shipped = fc.measured()["twin"]
    for key, got in now.items():
        want = shipped[key]
        for name, value in want.items():
            if name in ("text", "points"):
                continue
            assert got[name] == pytest.approx(value, abs=0.02), (key, name)  # the card rounds to 0.01
        assert got.get("points") == want.get("points"), key
