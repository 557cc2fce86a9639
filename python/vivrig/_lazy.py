"""Package attributes loaded on first use (PEP 562), so that importing a package for one light
name (the CLI's flags, `vivrig.__version__`) does not load numpy, scipy and python-control."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, where: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """`__getattr__` and `__dir__` for `package`, whose attribute `name` lives in the module
    `where[name]` (absolute, or relative to the package when it starts with a dot)."""

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        globals_of(package)[name] = value  # cached: the next access is a plain lookup
        return value

    def __dir__() -> list[str]:
        return sorted({*globals_of(package), *where})

    return __getattr__, __dir__


def globals_of(package: str) -> dict[str, Any]:
    """The namespace of the imported module `package`."""
    import sys

    return vars(sys.modules[package])
