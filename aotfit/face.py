"""A package face whose names are imported on first use (PEP 562 ``__getattr__``), so that
``import aotfit`` / ``import aotsim`` and the command lines stay fast."""

from __future__ import annotations

import importlib
from typing import Any, Callable, Mapping

__all__ = ["lazy_face"]


def lazy_face(
    package: str, names: Mapping[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``: each name of ``names`` (name -> the
    module that defines it) is imported when first asked for and kept in ``namespace``."""

    def getattr_(name: str) -> Any:
        if name in names:
            value = getattr(importlib.import_module(names[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def dir_() -> list[str]:
        return sorted(["__version__", *names])

    return getattr_, dir_
