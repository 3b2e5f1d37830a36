"""Well path: survey stations, minimum curvature, and values on a node grid.

Coordinates are north, east and true vertical depth (TVD, positive down) from
the hook's reference point at measured depth (MD) 0. Angles are radians:
inclination θ from vertical, azimuth φ clockwise from north.

Minimum curvature
-----------------
With station unit tangents :math:`t_i = (\\sin θ_i \\cos φ_i, \\sin θ_i \\sin φ_i,
\\cos θ_i)` (north, east, down), the dogleg of an interval is
:math:`β = 2 \\arcsin(|t_2 - t_1| / 2)` (stable for small β; equal to the
textbook :math:`\\arccos(\\cos Δθ - \\sin θ_1 \\sin θ_2 (1 - \\cos Δφ))`), the ratio
factor :math:`RF = (2/β) \\tan(β/2)` (→ 1 as β → 0) and the displacement
:math:`Δp = (ΔMD / 2)\\, RF\\, (t_1 + t_2)`.

Between two stations the path is a circular arc of curvature
:math:`κ = β / ΔMD` [1/m] in the plane of :math:`t_1, t_2`. With the in-plane
unit normal :math:`n = (t_2 - \\cos β\\, t_1) / \\sin β`, the tangent at
:math:`σ = s - MD_1` is the spherical interpolation (slerp)
:math:`t(σ) = \\cos(κσ) t_1 + \\sin(κσ) n`, and
:math:`p(σ) = p_1 + \\sin(κσ)/κ\\, t_1 + (1 - \\cos(κσ))/κ\\, n`; at σ = ΔMD this
is exactly the minimum-curvature station. Inclination, azimuth and their
rates follow from :math:`t` and :math:`dt/ds = κ(-\\sin(κσ) t_1 + \\cos(κσ) n)`:
:math:`dθ/ds = dt/ds \\cdot e_θ`, :math:`\\sin θ\\, dφ/ds = dt/ds \\cdot e_φ`, so that
:math:`κ^2 = (dθ/ds)^2 + \\sin^2 θ\\,(dφ/ds)^2`.

Conventions: curvature and rates are right-continuous at stations (a node on
a station takes the interval below it); on a vertical tangent the azimuth is
that of the direction the arc turns to (or the station's), and dφ/ds = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aotsim.errors import CaseError
from aotsim.units import ColumnSpec, read_csv_table

__all__ = ["Well", "WellNodes", "DEFAULT_HOLE_DIAMETER", "minimum_curvature", "tangents"]

#: Default hole (bit) diameter [m]: 8½ in.
DEFAULT_HOLE_DIAMETER: float = 8.5 * 0.0254

_TINY = 1e-12
FloatArray = NDArray[np.float64]


def tangents(inc: ArrayLike, azi: ArrayLike) -> FloatArray:
    """Unit tangents (north, east, down) for inclinations and azimuths [rad], shape (n, 3)."""
    inc = np.asarray(inc, dtype=float)
    azi = np.asarray(azi, dtype=float)
    return np.stack([np.sin(inc) * np.cos(azi), np.sin(inc) * np.sin(azi), np.cos(inc)], axis=-1)


def minimum_curvature(
    md: ArrayLike, inc: ArrayLike, azi: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Station positions by the minimum-curvature method.

    Parameters
    ----------
    md, inc, azi : array_like
        Measured depth [m], inclination [rad], azimuth [rad] at the stations.

    Returns
    -------
    tvd, north, east : numpy.ndarray
        Positions [m] relative to the first station.
    dogleg : numpy.ndarray
        Dogleg angle β [rad] of each of the ``n - 1`` intervals.
    """
    md = np.asarray(md, dtype=float)
    t = tangents(inc, azi)
    chord = np.linalg.norm(t[1:] - t[:-1], axis=1)
    beta = 2.0 * np.arcsin(np.clip(chord / 2.0, 0.0, 1.0))
    small = beta < 1e-6
    safe = np.where(small, 1.0, beta)
    rf = np.where(small, 1.0 + beta**2 / 12.0, 2.0 / safe * np.tan(safe / 2.0))
    step = 0.5 * np.diff(md)[:, None] * rf[:, None] * (t[1:] + t[:-1])
    pos = np.vstack([np.zeros((1, 3)), np.cumsum(step, axis=0)])
    return pos[:, 2], pos[:, 0], pos[:, 1], beta


def _fill_vertical_azimuths(inc: FloatArray, azi: FloatArray) -> FloatArray:
    """Replace the (meaningless) azimuth of vertical stations by the next inclined one's."""
    out = azi.copy()
    inclined = np.flatnonzero(np.abs(np.sin(inc)) > _TINY)
    if inclined.size == 0:
        return out
    for i in np.flatnonzero(np.abs(np.sin(inc)) <= _TINY):
        later = inclined[inclined > i]
        out[i] = azi[later[0]] if later.size else azi[inclined[inclined < i][-1]]
    return out


@dataclass(frozen=True, eq=False)
class WellNodes:
    """Well-path values on a node grid (s = 0 at the hook).

    Attributes
    ----------
    s : numpy.ndarray
        Arc length (= measured depth) of the nodes [m].
    inc, azi : numpy.ndarray
        Inclination and azimuth [rad].
    curvature : numpy.ndarray
        Path curvature κ (dogleg severity per length) [1/m].
    dinc_ds, dazi_ds : numpy.ndarray
        Inclination and azimuth rates dθ/ds, dφ/ds [rad/m].
    tvd : numpy.ndarray
        True vertical depth [m].
    """

    s: FloatArray
    inc: FloatArray
    azi: FloatArray
    curvature: FloatArray
    dinc_ds: FloatArray
    dazi_ds: FloatArray
    tvd: FloatArray

    @property
    def ds(self) -> float:
        """Node spacing [m]."""
        return float(self.s[1] - self.s[0]) if self.s.size > 1 else 0.0

    def to_dict(self) -> dict[str, list[float]]:
        """Plain-list dict of all arrays."""
        return {k: getattr(self, k).tolist() for k in self.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class Well:
    """A well path given by survey stations (minimum curvature between them).

    Build with :meth:`from_stations`, :meth:`from_sections` or
    :meth:`from_survey_csv`; the plain constructor takes already consistent
    arrays.

    Attributes
    ----------
    md : numpy.ndarray
        Measured depth of the stations [m], strictly increasing, ``md[0] = 0``.
    inc, azi : numpy.ndarray
        Inclination [rad] in [0, π] and azimuth [rad] in [0, 2π).
    tvd, north, east : numpy.ndarray
        Station positions [m].
    hole_diameter : float
        Open-hole (bit) diameter [m], used for the annular clearance.
    name : str
        Label.
    source : str or None
        Where the stations came from (survey file or "sections").
    """

    md: FloatArray
    inc: FloatArray
    azi: FloatArray
    tvd: FloatArray
    north: FloatArray
    east: FloatArray
    hole_diameter: float = DEFAULT_HOLE_DIAMETER
    name: str = ""
    source: str | None = field(default=None)

    def __post_init__(self) -> None:
        for k in ("md", "inc", "azi", "tvd", "north", "east"):
            arr = np.array(getattr(self, k), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, k, arr)
        n = self.md.size
        if n < 2 or any(getattr(self, k).shape != (n,) for k in ("inc", "azi", "tvd")):
            raise ValueError("Well needs at least two stations and arrays of equal length")
        if np.any(np.diff(self.md) <= 0):
            raise ValueError("Well.md must be strictly increasing")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Well):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, k), getattr(other, k)) for k in self.__dataclass_fields__
        )

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_stations(
        cls,
        md: ArrayLike,
        inc: ArrayLike,
        azi: ArrayLike,
        *,
        hole_diameter: float = DEFAULT_HOLE_DIAMETER,
        name: str = "",
        source: str | None = None,
    ) -> Well:
        """Build a well from stations [m, rad, rad] by minimum curvature.

        A tie-on station (MD 0, vertical) is prepended when ``md[0] > 0``.
        Azimuths are taken modulo 2π; vertical stations get the azimuth of
        the next inclined station (their azimuth is undefined).
        """
        md = np.asarray(md, dtype=float)
        inc = np.asarray(inc, dtype=float)
        azi = np.mod(np.asarray(azi, dtype=float), 2 * np.pi)
        if md[0] > 0:
            md, inc, azi = np.r_[0.0, md], np.r_[0.0, inc], np.r_[azi[0], azi]
        azi = _fill_vertical_azimuths(inc, azi)
        tvd, north, east, beta = minimum_curvature(md, inc, azi)
        if np.any(beta > np.pi - 1e-6):
            i = int(np.argmax(beta))
            raise CaseError(f"dogleg of ~180 deg between MD {md[i]:g} and {md[i + 1]:g} m")
        return cls(md, inc, azi, tvd, north, east, float(hole_diameter), name, source)

    @classmethod
    def from_sections(
        cls,
        *,
        kickoff_depth: float,
        build_rate: float,
        target_inclination: float,
        total_depth: float,
        azimuth: float = 0.0,
        second_kickoff_depth: float | None = None,
        second_build_rate: float | None = None,
        second_target_inclination: float | None = None,
        hole_diameter: float = DEFAULT_HOLE_DIAMETER,
        name: str = "",
    ) -> Well:
        """Vertical to a kick-off, build at a constant rate, hold; optionally build/drop again.

        Parameters
        ----------
        kickoff_depth : float
            MD of the kick-off point [m].
        build_rate : float
            Build rate [rad/m] (``5 deg/(30 m)`` = 2.909e-3 rad/m), > 0.
        target_inclination : float
            Inclination held after the build [rad], in (0, π).
        total_depth : float
            MD of the end of the well [m]; a build still going on there stops.
        azimuth : float
            Constant azimuth [rad].
        second_kickoff_depth, second_build_rate, second_target_inclination : float, optional
            A second curve (all three or none) starting at or after the end of the
            first build; it builds or drops (rate magnitude) to the second target.
        hole_diameter : float
            Hole diameter [m].
        name : str
            Label.

        Raises
        ------
        CaseError
            Naming the offending parameter.
        """
        bad = lambda key, msg: CaseError(msg, key=key)  # noqa: E731
        if not 0 < kickoff_depth <= total_depth:
            raise bad("kickoff_depth", f"must be in (0, total_depth], got {kickoff_depth:g} m")
        if not build_rate > 0:
            raise bad("build_rate", f"must be > 0, got {build_rate:g} rad/m")
        if not 0 < target_inclination < np.pi:
            raise bad("target_inclination", f"must be in (0, 180) deg, got {target_inclination:g}")
        md, inc = [0.0, kickoff_depth], [0.0, 0.0]
        curves = [(kickoff_depth, build_rate, target_inclination)]
        second = (second_kickoff_depth, second_build_rate, second_target_inclination)
        if any(v is not None for v in second):
            if any(v is None for v in second):
                raise bad(
                    "second_kickoff_depth",
                    "give all of second_kickoff_depth, "
                    "second_build_rate and second_target_inclination, or none",
                )
            kop2, rate2, target2 = second
            eob1 = kickoff_depth + target_inclination / build_rate
            if not eob1 <= kop2 < total_depth:  # type: ignore[operator]
                raise bad(
                    "second_kickoff_depth",
                    f"must be in [end of first build {eob1:g} m, total_depth), got {kop2:g} m",
                )
            if not abs(rate2) > 0 or not 0 <= target2 <= np.pi:  # type: ignore[operator]
                raise bad("second_build_rate", "needs a non-zero rate and a target in [0, 180] deg")
            curves.append((kop2, abs(rate2), target2))  # type: ignore[arg-type]
        for kop, rate, target in curves:
            if kop > md[-1]:
                md.append(kop)
                inc.append(inc[-1])
            start = inc[-1]
            end_md = kop + abs(target - start) / rate
            if end_md >= total_depth:
                inc_td = start + np.sign(target - start) * rate * (total_depth - kop)
                md.append(total_depth)
                inc.append(float(inc_td))
                break
            md.append(end_md)
            inc.append(target)
        if md[-1] < total_depth:
            md.append(total_depth)
            inc.append(inc[-1])
        md_a, keep = np.unique(np.asarray(md), return_index=True)
        inc_a = np.asarray(inc)[keep]
        return cls.from_stations(
            md_a,
            inc_a,
            np.full(md_a.size, azimuth),
            hole_diameter=hole_diameter,
            name=name,
            source="sections",
        )

    @classmethod
    def from_survey_csv(
        cls,
        path: str | PathLike[str],
        *,
        hole_diameter: float = DEFAULT_HOLE_DIAMETER,
        name: str = "",
    ) -> Well:
        """Read a survey CSV with columns ``md``, ``inc``, ``azi``.

        Units go in brackets in the header (``md [ft], inc [deg], azi [rad]``);
        without brackets md is in m and the angles in degrees.

        Raises
        ------
        CaseError
            Naming the file and line: missing column, non-number, md not
            increasing, inclination outside [0, 180] deg, fewer than 2 stations.
        """
        cols = (
            ColumnSpec("md", "m", "m", aliases=("depth", "measured_depth")),
            ColumnSpec("inc", "rad", "deg", aliases=("incl", "inclination")),
            ColumnSpec("azi", "rad", "deg", aliases=("az", "azimuth")),
        )
        data, lines = read_csv_table(path, cols)
        md, inc, azi = data["md"], data["inc"], data["azi"]
        if md.size < 2:
            raise CaseError("a survey needs at least two stations", file=path)
        for k in range(md.size):
            if md[k] < 0 or (k > 0 and md[k] <= md[k - 1]):
                raise CaseError(
                    f"md must be >= 0 and strictly increasing, got {md[k]:g} m",
                    key="md",
                    file=path,
                    line=int(lines[k]),
                )
            if not -1e-9 <= inc[k] <= np.pi + 1e-9:
                raise CaseError(
                    f"inc must be within [0, 180] deg, got {np.degrees(inc[k]):g} deg",
                    key="inc",
                    file=path,
                    line=int(lines[k]),
                )
        try:
            return cls.from_stations(
                md,
                np.clip(inc, 0.0, np.pi),
                azi,
                hole_diameter=hole_diameter,
                name=name,
                source=str(path),
            )
        except CaseError as exc:
            raise exc.with_context(file=path) from None

    # ------------------------------------------------------------------ geometry
    @property
    def total_depth(self) -> float:
        """MD of the last station [m]."""
        return float(self.md[-1])

    @cached_property
    def _arcs(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Per interval: start tangent t1, in-plane normal n, curvature κ; station positions."""
        t = tangents(self.inc, self.azi)
        t1, t2 = t[:-1], t[1:]
        beta = 2.0 * np.arcsin(np.clip(np.linalg.norm(t2 - t1, axis=1) / 2.0, 0.0, 1.0))
        straight = beta < _TINY
        nrm = t2 - np.cos(beta)[:, None] * t1
        length = np.linalg.norm(nrm, axis=1)
        nrm = np.where(straight[:, None], 0.0, nrm / np.where(length > 0, length, 1.0)[:, None])
        kappa = np.where(straight, 0.0, beta / np.diff(self.md))
        pos = np.stack([self.north, self.east, self.tvd], axis=1)
        return t1, nrm, kappa, pos

    def _evaluate(self, s: ArrayLike) -> dict[str, FloatArray]:
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        tol = 1e-9 * max(1.0, self.total_depth)
        if np.any(s_arr < self.md[0] - tol) or np.any(s_arr > self.md[-1] + tol):
            raise ValueError(f"s outside the well [0, {self.total_depth:g}] m")
        t1a, nrma, kappaa, posa = self._arcs
        i = np.clip(np.searchsorted(self.md, s_arr, side="right") - 1, 0, self.md.size - 2)
        t1, nrm, kappa = t1a[i], nrma[i], kappaa[i]
        sig = s_arr - self.md[i]
        a = kappa * sig
        ca, sa = np.cos(a)[:, None], np.sin(a)[:, None]
        t = ca * t1 + sa * nrm
        dt = kappa[:, None] * (-sa * t1 + ca * nrm)
        f1 = sig * np.sinc(a / np.pi)  # sin(a)/κ
        f2 = sig * (a / 2.0) * np.sinc(a / (2 * np.pi)) ** 2  # (1 - cos a)/κ
        pos = posa[i] + f1[:, None] * t1 + f2[:, None] * nrm
        horiz = np.hypot(t[:, 0], t[:, 1])
        inc = np.arctan2(horiz, t[:, 2])
        azi = np.arctan2(t[:, 1], t[:, 0])
        vertical = horiz <= _TINY
        if np.any(vertical):
            turn = np.hypot(nrm[:, 0], nrm[:, 1]) > _TINY
            azi_turn = np.arctan2(nrm[:, 1], nrm[:, 0])
            azi = np.where(vertical, np.where(turn, azi_turn, self.azi[i]), azi)
        azi = np.mod(azi, 2 * np.pi)
        e_th = np.stack([np.cos(inc) * np.cos(azi), np.cos(inc) * np.sin(azi), -np.sin(inc)], 1)
        e_ph = np.stack([-np.sin(azi), np.cos(azi), np.zeros_like(azi)], axis=1)
        dinc = np.einsum("ij,ij->i", dt, e_th)
        sin_inc = np.sin(inc)
        dazi = np.where(
            sin_inc > _TINY,
            np.einsum("ij,ij->i", dt, e_ph) / np.where(sin_inc > _TINY, sin_inc, 1.0),
            0.0,
        )
        return {
            "s": s_arr,
            "inc": inc,
            "azi": azi,
            "curvature": kappa,
            "dinc_ds": dinc,
            "dazi_ds": dazi,
            "tvd": pos[:, 2],
            "north": pos[:, 0],
            "east": pos[:, 1],
        }

    def _pick(self, s: ArrayLike, key: str) -> Any:
        out = self._evaluate(s)[key]
        return float(out[0]) if np.ndim(s) == 0 else out

    def inclination(self, s: ArrayLike) -> Any:
        """Inclination θ(s) [rad] along the arcs (float for a scalar ``s``)."""
        return self._pick(s, "inc")

    def azimuth(self, s: ArrayLike) -> Any:
        """Azimuth φ(s) [rad] in [0, 2π) along the arcs."""
        return self._pick(s, "azi")

    def curvature(self, s: ArrayLike) -> Any:
        """Curvature κ(s) [1/m] (dogleg severity per length; right-continuous at stations)."""
        return self._pick(s, "curvature")

    def tvd_at(self, s: ArrayLike) -> Any:
        """True vertical depth at arc length ``s`` [m]."""
        return self._pick(s, "tvd")

    def position(self, s: ArrayLike) -> FloatArray:
        """(north, east, tvd) [m] at arc length ``s``, shape (n, 3)."""
        out = self._evaluate(s)
        return np.stack([out["north"], out["east"], out["tvd"]], axis=1)

    def nodes(self, ds: float, length: float | None = None) -> WellNodes:
        """Values on a uniform grid from s = 0 to ``length`` with spacing ≤ ``ds``.

        Parameters
        ----------
        ds : float
            Largest allowed node spacing [m].
        length : float, optional
            End of the grid [m] (bit depth); default the total depth.
        """
        end = self.total_depth if length is None else float(length)
        if not ds > 0 or not 0 < end <= self.total_depth * (1 + 1e-12):
            raise ValueError(f"need ds > 0 and 0 < length <= {self.total_depth:g} m")
        n = max(1, int(np.ceil(end / ds - 1e-9)))
        return self.at(np.linspace(0.0, min(end, self.total_depth), n + 1))

    def at(self, s: ArrayLike) -> WellNodes:
        """Values at arbitrary arc lengths ``s`` [m] (any order), as a :class:`WellNodes`."""
        out = self._evaluate(s)
        return WellNodes(**{k: out[k] for k in WellNodes.__dataclass_fields__})

    @property
    def dogleg(self) -> FloatArray:
        """Dogleg angle β [rad] of each interval."""
        return self._arcs[2] * np.diff(self.md)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists for arrays), SI units."""
        out: dict[str, Any] = {
            k: getattr(self, k).tolist() for k in ("md", "inc", "azi", "tvd", "north", "east")
        }
        out.update(hole_diameter=self.hole_diameter, name=self.name, source=self.source)
        return out
