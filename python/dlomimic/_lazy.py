"""Names a package loads on first use (PEP 562), so that importing it stays cheap: `import dlomimic`
loads no simulator, no h5py, no OpenCV."""
from __future__ import annotations

import importlib
from typing import Callable, Iterable, Mapping

__all__ = ["lazy_attributes"]


def lazy_attributes(package: str, names: Mapping[str, str], submodules: Iterable[str] = (),
                    exported: Iterable[str] | None = None) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The `__getattr__` and `__dir__` of `package`: `names` maps an attribute to the submodule
    (relative to the package) that defines it; `submodules` are reachable as attributes;
    `__dir__` lists `exported` (default: `names`)."""
    submodules = tuple(submodules)
    shown = sorted(names if exported is None else exported)

    def __getattr__(name: str):
        if name in submodules:
            return importlib.import_module(f".{name}", package)
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        setattr(importlib.import_module(package), name, value)  # later look-ups skip __getattr__
        return value

    def __dir__() -> list[str]:
        return shown

    return __getattr__, __dir__
