"""Exception hierarchy of aotsim: small subclasses of the standard exceptions.

Messages name the file, the line or key, and what was expected, so a command
line front end can print them as one line. The context (file, line, key) is
also kept as attributes for programs that want to react to it.

All three exceptions pickle with their attributes intact (parameter sweeps run
cases in worker processes and send failures back).
"""

from __future__ import annotations

from os import PathLike
from typing import Any

__all__ = ["CaseError", "UnstableStepError", "SimulationError"]


def _rebuild(cls: type, detail: str, state: dict[str, Any]) -> Exception:
    """Re-create an exception from its detail text and context (pickle helper)."""
    return cls(detail, **state)


class CaseError(ValueError):
    """A case file, survey file or override cannot be used.

    Parameters
    ----------
    detail : str
        What is wrong and what was expected.
    key : str, optional
        Dotted key path inside the case (``"oscillator.frequency"``) or a
        column name of a CSV file.
    file : str or path-like, optional
        The file being read.
    line : int, optional
        1-based line number in ``file``.

    Notes
    -----
    The message reads ``"<file>:<line>: <key>: <detail>"`` with the parts that
    are known.
    """

    def __init__(
        self,
        detail: str,
        *,
        key: str | None = None,
        file: str | PathLike[str] | None = None,
        line: int | None = None,
    ) -> None:
        self.detail = detail
        self.key = key
        self.file = None if file is None else str(file)
        self.line = line
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file if self.line is None else f"{self.file}:{self.line}"
        elif self.line is not None:
            where = f"line {self.line}"
        parts = [p for p in (where, self.key) if p]
        return ": ".join([*parts, self.detail])

    def with_context(
        self,
        *,
        file: str | PathLike[str] | None = None,
        key_prefix: str | None = None,
    ) -> CaseError:
        """Return a copy with a file filled in and/or the key prefixed.

        Parameters
        ----------
        file : str or path-like, optional
            Used only when this error does not name a file yet.
        key_prefix : str, optional
            Prepended to the key with a dot (``"well"`` + ``"total_depth"``).

        Returns
        -------
        CaseError
            A new exception of the same class.
        """
        key = self.key
        if key_prefix:
            key = key_prefix if key is None else f"{key_prefix}.{key}"
        return type(self)(
            self.detail,
            key=key,
            file=self.file if self.file is not None else file,
            line=self.line,
        )

    def __reduce__(self) -> tuple[Any, ...]:
        state = {"key": self.key, "file": self.file, "line": self.line}
        return (_rebuild, (type(self), self.detail, state))


class UnstableStepError(ValueError):
    """A requested time step violates the explicit scheme's stability limit.

    Parameters
    ----------
    detail : str
        Explanation.
    dt : float, optional
        Requested time step [s].
    dt_max : float, optional
        Largest stable time step [s] (CFL limit ``ds / c_max``).
    """

    def __init__(self, detail: str, *, dt: float | None = None, dt_max: float | None = None):
        self.detail = detail
        self.dt = dt
        self.dt_max = dt_max
        extra = ""
        if dt is not None and dt_max is not None:
            extra = f" (dt = {dt:.6g} s > dt_max = {dt_max:.6g} s)"
        super().__init__(detail + extra)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.detail, {"dt": self.dt, "dt_max": self.dt_max}))


class SimulationError(RuntimeError):
    """A simulation produced non-finite or exploding values.

    Parameters
    ----------
    detail : str
        Explanation (what blew up).
    step : int, optional
        Time-step index at which it was detected.
    node : int, optional
        Node index (0 = hook) where it was detected.
    time : float, optional
        Simulated time [s] at detection.
    """

    def __init__(
        self,
        detail: str,
        *,
        step: int | None = None,
        node: int | None = None,
        time: float | None = None,
    ) -> None:
        self.detail = detail
        self.step = step
        self.node = node
        self.time = time
        where = [
            f"{name} {value}"
            for name, value in (("step", step), ("node", node))
            if value is not None
        ]
        if time is not None:
            where.append(f"t = {time:.6g} s")
        super().__init__(detail + (f" (at {', '.join(where)})" if where else ""))

    def __reduce__(self) -> tuple[Any, ...]:
        state = {"step": self.step, "node": self.node, "time": self.time}
        return (_rebuild, (type(self), self.detail, state))
