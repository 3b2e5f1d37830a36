"""A read-only dict that still pickles (unlike :class:`types.MappingProxyType`)."""

from __future__ import annotations

from typing import Any


class _FrozenDict(dict):
    """A dict that refuses mutation but still pickles and serialises to JSON."""

    def _readonly(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("Log mappings are read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _readonly  # type: ignore
    __ior__ = _readonly  # type: ignore

    def __reduce__(self) -> tuple[type, tuple[dict]]:
        return (type(self), (dict(self),))


def _freeze(value: Any) -> Any:
    """`value` with every dict inside it (also in lists and tuples) made read-only."""
    if isinstance(value, dict):
        return _FrozenDict({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value
