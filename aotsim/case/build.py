"""A case file read into a frozen :class:`Case`: :func:`load_case`, :func:`build_case`
and :meth:`Case.replace` (dotted overrides, rebuilt through the same checks)."""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from aotsim.case.keys import OPTIONAL_TABLES, TABLES, TOP
from aotsim.case.parts import build_fluids, build_string, build_well, oscillator_drive
from aotsim.case.settings import Friction, Numerics
from aotsim.case.string import DrillString, Fluid, Operation, Oscillator, Pump, StringNodes
from aotsim.case.values import check_keys, checked_table
from aotsim.case.well import Well, WellNodes
from aotsim.errors import CaseError

__all__ = ["Case", "load_case", "build_case", "PURPOSES"]

#: what a case is read for: a dynamic run needs every table, a static hook load only
#: the well, the string and the mud's density
PURPOSES = ("run", "hookload")


def build_case(
    raw: Mapping[str, Any], path: str | Path | None = None, purpose: str = "run"
) -> Case:
    """Validate a parsed case table (as from TOML) and build a :class:`Case`.

    Parameters
    ----------
    raw : mapping
        Tables as in the file; numbers in SI or unit strings.
    path : str or path, optional
        The case file: named in errors, base of a relative ``well.survey``.
    purpose : {"run", "hookload"}
        ``"hookload"`` needs only ``[well]``, ``[[string.sections]]`` and
        ``[fluid] density``: a missing ``[operation]`` is tripping with no WOB,
        a missing ``[oscillator]`` is none (``Case.oscillator`` None), a fluid
        without viscosity has no drag. Tables that are given are checked as
        for a run.
    """
    if purpose not in PURPOSES:
        raise ValueError(f"purpose must be one of {PURPOSES}, got {purpose!r}")
    file = None if path is None else Path(path)
    base = file.parent if file is not None else Path.cwd()
    top = dict(check_keys(raw, TOP, "", file))
    static = purpose == "hookload"
    if static:
        top.setdefault("operation", {"rop": 0.0, "wob": 0.0})
        fl = dict(top.get("fluid", {}))
        if isinstance(fl, dict) and "viscosity" not in fl and "shear_coefficient" not in fl:
            fl["shear_coefficient"] = 0.0
            top["fluid"] = fl
    for k in TOP[1:]:
        if k not in top and k not in OPTIONAL_TABLES and not (static and k == "oscillator"):
            raise CaseError("required table missing", key=k, file=file)
    name = top.get("name", file.stem if file is not None else "case")
    if not isinstance(name, str):
        raise CaseError(f"expected a string, got {name!r}", key="name", file=file)
    well_in, well = build_well(top["well"], file, base)
    string_in, string = build_string(top["string"], well.total_depth, file)
    inputs: dict[str, Any] = {"name": name, "well": well_in, "string": {"sections": string_in}}
    objs: dict[str, Any] = {}
    for t, cls in (
        ("fluid", Fluid),
        ("operation", Operation),
        ("oscillator", Oscillator),
        ("numerics", Numerics),
        ("friction", Friction),
    ):
        if t == "oscillator" and static and "oscillator" not in top:
            objs["pump"], objs[t] = None, None
            continue
        d = checked_table(top.get(t, {}), TABLES[t], t, file)
        if t == "friction" and d["params"] is None:
            d["params"] = {"mu_c": 0.25}
        inputs[t] = {k: v for k, v in d.items() if v is not None}
        if t == "oscillator":
            objs["pump"], d = oscillator_drive(d, top.get("pump"), objs["fluid"].density, file)
        try:
            objs[t] = cls(**d)
        except ValueError as exc:
            raise CaseError(str(exc), key=t, file=file) from None
    if objs["pump"] is not None:
        inputs["pump"] = objs["pump"].to_dict()
    inputs["fluids"] = build_fluids(top.get("fluids", {}), inputs["fluid"], file)
    inputs["wob"] = checked_table(top.get("wob", {}), TABLES["wob"], "wob", file)
    if max(s.od for s in string.sections) >= well.hole_diameter:
        raise CaseError(
            "a string OD reaches the hole diameter", key="well.hole_diameter", file=file
        )
    if objs["oscillator"] is not None and objs["oscillator"].distance_from_bit >= well.total_depth:
        raise CaseError(
            "tool would be above the hook", key="oscillator.distance_from_bit", file=file
        )
    return Case(
        name=name,
        path=file,
        well=well,
        string=string,
        inputs=inputs,
        purpose=purpose,
        wob_index=inputs["wob"]["index"],
        **objs,
    )


def load_case(
    path: str | Path, overrides: Mapping[str, Any] | None = None, purpose: str = "run"
) -> Case:
    """Read a TOML case file, optionally with dotted ``overrides`` (see :meth:`Case.replace`).

    ``purpose="hookload"`` reads a file with only the well, the string and the
    mud density (:func:`build_case`)."""
    file = Path(path)
    try:
        with open(file, "rb") as fh:
            raw = tomllib.load(fh)
    except OSError as exc:
        raise CaseError(f"cannot read case file ({exc.strerror})", file=file) from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"invalid TOML: {exc}", file=file) from None
    case = build_case(raw, file, purpose)
    return case.replace(overrides) if overrides else case


def _set_dotted(tree: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.replace("[", ".").replace("]", "").split(".")
    node: Any = tree
    for i, p in enumerate(parts[:-1]):
        nxt = node[int(p)] if isinstance(node, list) else node.get(p)
        if nxt is None:
            if isinstance(node, list):
                raise CaseError("no such section", key=dotted)
            nxt = node[p] = [] if parts[i + 1].isdigit() else {}
        if isinstance(nxt, list) and not parts[i + 1].isdigit():
            raise CaseError("expected an index, e.g. string.sections.0.od", key=dotted)
        if isinstance(nxt, list) and int(parts[i + 1]) >= len(nxt):
            raise CaseError(f"index out of range (there are {len(nxt)})", key=dotted)
        node = nxt
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif value is None:
        node.pop(last, None)
    else:
        node[last] = value


@dataclass(frozen=True)
class Case:
    """A complete, validated simulation case (SI units throughout).

    Attributes
    ----------
    name : str
        Case name.
    path : pathlib.Path or None
        File it was read from.
    well : Well
        Well path (``well.hole_diameter`` included).
    string : DrillString
        Sections from the bit up, top section fitted so the bit is at total depth.
    fluid, operation, oscillator, numerics, friction
        See :class:`Fluid`, :class:`Operation`, :class:`Oscillator`,
        :class:`Numerics`, :class:`Friction`.
    inputs : dict
        The validated input tables (SI numbers) the case was built from.
    pump : Pump or None
        The ``[pump]`` table, when the flow rate drives the tool.
    purpose : {"run", "hookload"}
        What the case was read for (:func:`build_case`).
    wob_index : {"net", "static_to_dynamic"}
        ``[wob] index``: the reading of ΔWOB that ``delta_wob`` reports
        (:mod:`aotsim.solver.wob`; both are always computed).
    """

    name: str
    path: Path | None
    well: Well
    string: DrillString
    fluid: Fluid
    operation: Operation
    oscillator: Oscillator | None
    numerics: Numerics
    friction: Friction
    inputs: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
    pump: Pump | None = None
    purpose: str = "run"
    wob_index: str = "net"

    def replace(self, overrides: Mapping[str, Any] | None = None, /, **kw: Any) -> Case:
        """A new case with dotted keys overridden, e.g. ``{"oscillator.force_amplitude": 20e3}``.

        Values follow the file rules (SI numbers or unit strings); ``None``
        removes a key (back to its default). Sections are addressed as
        ``string.sections.0.od`` or ``string.sections[0].od``.
        """
        tree = copy.deepcopy(self.inputs)
        for key, value in {**(overrides or {}), **kw}.items():
            try:
                _set_dotted(tree, key, value)
            except CaseError as exc:
                raise exc.with_context(file=self.path) from None
        return build_case(tree, self.path, self.purpose)

    @property
    def fluid_names(self) -> tuple[str, ...]:
        """Names of the per-fluid tables ``[fluids.NAME]``."""
        return tuple(self.inputs.get("fluids", {}))

    def for_fluid(self, name: str | None) -> Case:
        """This case with ``[fluid]`` taken from ``[fluids.NAME]`` (unchanged if there is none).

        The values of the named table override the base ``[fluid]``; giving a
        viscosity drops a base shear coefficient and vice versa.
        """
        table = self.inputs.get("fluids", {}).get(name) if name else None
        if not table:
            return self
        over: dict[str, Any] = {f"fluid.{k}": v for k, v in table.items()}
        if "viscosity" in table and "shear_coefficient" not in table:
            over["fluid.shear_coefficient"] = None
        if "shear_coefficient" in table and "viscosity" not in table:
            over["fluid.viscosity"] = None
        return self.replace(over)

    def node_grid(self, length: float | None = None) -> tuple[WellNodes, StringNodes]:
        """Well and string values on the grid of spacing ≤ ``numerics.ds`` up to ``length``."""
        end = self.well.total_depth if length is None else float(length)
        wn = self.well.nodes(self.numerics.ds, end)
        return wn, self.string.at(wn.s, self.fluid.density, end)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict of every part (SI units)."""
        out: dict[str, Any] = {
            "name": self.name,
            "path": None if self.path is None else str(self.path),
        }
        for k in ("well", "string", "fluid", "operation", "oscillator", "numerics", "friction"):
            obj = getattr(self, k)
            out[k] = None if obj is None else obj.to_dict()
        out["pump"] = None if self.pump is None else self.pump.to_dict()
        out["wob"] = {"index": self.wob_index}
        return out
