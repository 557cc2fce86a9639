"""The warnings a record made in simulated water carries: the entries of the water model's
fidelity card (`vivrig.experiments.fidelity_card`) whose region holds the run, as `vivrig
analyze` and `vivrig.analyze` give them."""

from __future__ import annotations

import json


def warnings(attribute: str) -> list[str]:
    """One line per card entry a record's `water_fidelity` attribute says its run falls in:
    the feature, the literature's value and source, the twin's (none if absent or unreadable)."""
    try:
        got = json.loads(attribute) if attribute else {}
    except (json.JSONDecodeError, TypeError):
        return []
    if not isinstance(got, dict):
        return []
    by_key = {e.get("key"): e for e in got.get("card", []) if isinstance(e, dict)}
    out = []
    for key in got.get("applies", []):
        e = by_key.get(key)
        if e:
            out.append(
                f"the twin's water is known to differ here ({e['region']}): {e['feature']}; "
                f"literature: {e['literature']} ({e['source']}); the twin: {e['twin']} "
                f"(docs/fluid-models.md, Fidelity card)"
            )
    return out
