"""Hook load against bit depth, per operating mode: the result of
:func:`aotsim.hookload.static.hookload_vs_depth`, a read-only mapping that also shows
itself in a notebook (table, data frame with units, ``.plot()``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

import numpy as np

__all__ = ["HookLoadCurves"]


@dataclass(frozen=True, eq=False)
class HookLoadCurves(Mapping):
    """``curves["depth"]`` [m] and ``curves[mode]`` [N] for every mode computed.

    A mapping as before (``"depth"`` and each mode name are its keys), plus
    ``to_pandas()`` (one row per depth, ``depth [m]`` and ``<mode> [N]``),
    ``_repr_html_`` and ``plot(ax)`` (hook load against depth, with measured points).
    """

    depth: np.ndarray
    loads: Mapping[str, np.ndarray]
    mu: float | None = None
    contact: str | None = None
    block_weight: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def __getitem__(self, key: str) -> np.ndarray:
        if key == "depth":
            return self.depth
        return self.loads[key]

    def __iter__(self) -> Iterator[str]:
        yield "depth"
        yield from self.loads

    def __len__(self) -> int:
        return 1 + len(self.loads)

    @property
    def modes(self) -> tuple[str, ...]:
        return tuple(self.loads)

    def to_pandas(self):
        """One row per bit depth: ``depth [m]`` and the hook load of each mode ``[N]``."""
        import pandas as pd

        cols = {f"{m} [N]": v for m, v in self.loads.items()}
        return pd.DataFrame({"depth [m]": self.depth} | cols)

    def plot(self, ax: Any = None, measured: Mapping[str, Any] | None = None) -> Any:
        """Hook load [kN] against bit depth for every mode (:func:`~aotsim.hookload.figures.
        draw_hookload`); ``measured``: :func:`~aotsim.hookload.static.read_measured`'s points."""
        from aotsim.hookload.figures import draw_hookload

        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(7, 4.5)).add_subplot()
        return draw_hookload(self, ax, measured)

    def _repr_html_(self) -> str:
        from aotfit.htmlout import html_table

        rows = [(f"{d:.0f}", *(f"{self.loads[m][i] / 1e3:.1f}" for m in self.modes))
                for i, d in enumerate(self.depth)]  # fmt: skip
        cap = f"hook load against bit depth (μ {self.mu}, contact {self.contact})"
        return html_table(["depth [m]", *(f"{m} [kN]" for m in self.modes)], rows, cap)

    def __repr__(self) -> str:
        return (
            f"HookLoadCurves({len(self.depth)} depths {self.depth.min():.0f}–"
            f"{self.depth.max():.0f} m, modes {', '.join(self.modes)})"
        )
