"""Declared once: the core's Rust types are the source of the run configuration, the outcome,
the channel table and the documents around them. Python's models, its TypedDicts and stub, and
the docs' tables are each held to them here."""

import fnmatch
import re
from pathlib import Path
from typing import Any

import pytest

from vivrig import _core, typegen
from vivrig.runtime import core_config as cc
from vivrig.runtime.channels import CHANNELS, markdown_table
from vivrig.runtime.experiment import Experiment, SupervisorSpec

ROOT = Path(__file__).resolve().parents[2]


def _shape(s: Any, defs: dict[str, Any]) -> Any:
    """A schema reduced to what both generators must agree on: an object's fields with their
    shapes, a tagged union's variants by their `kind`, an array's items (a fixed-length array
    as the tuple it is), a scalar's kind (int and float both as numbers, nullable as its type).
    Whether a field is required is not compared: Python dumps every field of its models, and
    where it has a default of its own the core still gets a value."""
    if isinstance(s, dict) and "$ref" in s and len(set(s) - {"$ref", "description", "default", "title"}) == 0:
        return _shape(defs[s["$ref"].rsplit("/", 1)[1]], defs)
    if s is True or s == {} or not isinstance(s, dict):
        return "any"
    for key in ("oneOf", "anyOf"):
        if key in s:
            parts = [p for p in s[key] if p.get("type") != "null"]
            if len(parts) == 1:
                return _shape(parts[0], defs)
            shapes = [_shape(p, defs) for p in parts]
            if all(isinstance(x, dict) and "kind" in x.get("fields", {}) for x in shapes):
                return {"union": {x["fields"]["kind"][0]: x for x in shapes}}
            if all(isinstance(x, tuple) and x[0] == "const" for x in shapes):
                return ("enum", frozenset(x[1] for x in shapes))
            return {"any of": sorted(map(repr, shapes))}
    if "const" in s:
        return ("const", s["const"])
    if "enum" in s:
        return ("enum", frozenset(v for v in s["enum"] if v is not None))
    t = s.get("type")
    if isinstance(t, list):
        t = next(x for x in t if x != "null")
    if t == "object" or "properties" in s:
        fields = {
            k: _kind_of(v) if k == "kind" else _shape(v, defs) for k, v in s.get("properties", {}).items()
        }
        return {"fields": fields}
    if t == "array":
        if "prefixItems" in s:
            return ("tuple", tuple(_shape(v, defs) for v in s["prefixItems"]))
        item = _shape(s.get("items", True), defs)
        n = s.get("minItems") if s.get("minItems") == s.get("maxItems") else None
        return ("tuple", (item,) * n) if n else ("array", item)
    return {"integer": "number", "number": "number"}.get(t, t)


def _kind_of(s: dict[str, Any]) -> Any:
    return s.get("const", s.get("default", (s.get("enum") or [None])[0]))


def _diff(a: Any, b: Any, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() == {"fields"}:
        fa, fb = a["fields"], b["fields"]
        out = [f"{path}.{k}: only in Rust" for k in fa.keys() - fb.keys()]
        out += [f"{path}.{k}: only in Python" for k in fb.keys() - fa.keys()]
        for k in (fa.keys() & fb.keys()) - {"kind"}:
            out += _diff(fa[k], fb[k], f"{path}.{k}")
        return out
    if isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() == {"union"}:
        ua, ub = a["union"], b["union"]
        out = [f"{path}: variant {k!r} only in Rust" for k in ua.keys() - ub.keys()]
        out += [f"{path}: variant {k!r} only in Python" for k in ub.keys() - ua.keys()]
        for k in ua.keys() & ub.keys():
            out += _diff(ua[k], ub[k], f"{path}<{k}>")
        return out
    if isinstance(a, tuple) and isinstance(b, tuple) and a[:1] == b[:1] == ("array",):
        return _diff(a[1], b[1], f"{path}[]")
    if isinstance(a, tuple) and isinstance(b, tuple) and a[:1] == b[:1] == ("tuple",):
        return [
            d for i, (x, y) in enumerate(zip(a[1], b[1], strict=True)) for d in _diff(x, y, f"{path}[{i}]")
        ]
    if a == "any" or b == "any" or a == b:
        return []
    return [f"{path}: Rust {a!r}, Python {b!r}"]


def test_pythons_run_configuration_is_the_cores_field_for_field():
    rust = _core.schemas()["RunConfig"]
    py = cc.RunConfig.model_json_schema()
    differences = _diff(
        _shape(rust, rust.get("$defs", {})),
        _shape(py, py.get("$defs", {})),
        "RunConfig",
    )
    # Python passes the nonlinear structure's spring and damper through as dicts, which the
    # core checks (`NonlinearStructure`): their shapes are the core's alone
    differences = [d for d in differences if ".spring" not in d and ".damper" not in d]
    assert not differences, "\n".join(differences)


def test_the_typed_dicts_are_generated_from_the_schemas_as_committed():
    want = typegen.formatted(typegen.generate(_core.schemas()))
    assert typegen.OUT.read_text() == want, "run `python -m vivrig.typegen` and commit the result"


def test_the_run_format_docs_show_the_channel_table():
    page = (ROOT / "docs" / "run-format.md").read_text()
    assert markdown_table() in page, "docs/run-format.md's channel table differs from the core's"
    assert {c.source for c in CHANNELS} == {"sensor", "loop", "truth"}


def _table_keys(page: str, heading: str) -> list[str]:
    """The backticked keys of the first column of the table under `heading`."""
    section = page.split(heading, 1)[1]
    table = re.search(r"((?:^\|.*\n)+)", section, flags=re.M).group(1)
    rows = re.findall(r"^\| ([^|]+) \|", table, flags=re.M)
    return [k for row in rows[1:] for k in re.findall(r"`([^`]+)`", row)]


def _resolves(model: type, key: str) -> bool:
    head, _, rest = key.partition(".")
    fields = model.model_fields
    if "*" in head:
        return any(fnmatch.fnmatchcase(f, head) for f in fields)
    if head not in fields:
        return False
    if not rest or rest == "*":
        return True
    sub = fields[head].annotation
    sub = next((a for a in getattr(sub, "__args__", (sub,)) if hasattr(a, "model_fields")), sub)
    return hasattr(sub, "model_fields") and _resolves(sub, rest)


def test_the_docs_experiment_key_table_names_every_key_and_only_real_ones():
    keys = _table_keys((ROOT / "docs" / "runtime.md").read_text(), "## Experiment keys")
    unknown = [k for k in keys if not _resolves(Experiment, k)]
    assert not unknown, f"docs/runtime.md names keys the experiment does not have: {unknown}"
    tops = {k.partition(".")[0] for k in keys}
    missing = set(Experiment.model_fields) - tops
    assert not missing, f"docs/runtime.md's key table leaves out {sorted(missing)}"


@pytest.mark.parametrize("spec", [SupervisorSpec])
def test_the_docs_supervisor_table_gives_each_limit_its_default(spec):
    page = (ROOT / "docs" / "runtime.md").read_text()
    shown = dict(re.findall(r"`supervisor\.(\w+)` \(([\d.]+)", page))
    assert shown, "docs/runtime.md's supervisor table"
    for key, value in shown.items():
        assert key in spec.model_fields, key
        assert float(value) == spec.model_fields[key].default, (key, value)
