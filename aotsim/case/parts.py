"""Building the parts of a case from its checked tables: the well, the string's
sections, the oscillator's drive (given, or from the pump) and the per-fluid tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from aotsim.case.keys import PUMP_RATING, STRING_SECTION, TABLES, WELL, SECTION_KEYS
from aotsim.case.string import DrillString, Fluid, Pump, Section
from aotsim.case.values import check_keys, checked_table, checked_value
from aotsim.case.well import Well
from aotsim.errors import CaseError


def build_well(raw: Any, file: Path | None, base: Path) -> tuple[dict[str, Any], Well]:
    w = checked_table(raw, WELL, "well", file)
    given = set(raw)
    sections = given & set(SECTION_KEYS)
    if w["survey"] is not None:
        if sections:
            raise CaseError(
                "give either survey or the section keys, not both",
                key=f"well.{sorted(sections)[0]}",
                file=file,
            )
        survey = Path(w["survey"])
        path = survey if survey.is_absolute() else base / survey
        well = Well.from_survey_csv(path, hole_diameter=w["hole_diameter"])
        keep = {"survey": w["survey"], "hole_diameter": w["hole_diameter"]}
        return keep, well
    for k in ("kickoff_depth", "build_rate", "target_inclination", "total_depth"):
        if w[k] is None:
            raise CaseError(
                'required key missing (or give survey = "file.csv")', key=f"well.{k}", file=file
            )
    keep = {k: v for k, v in w.items() if k != "survey" and v is not None}
    try:
        well = Well.from_sections(**keep)
    except CaseError as exc:
        raise exc.with_context(file=file, key_prefix="well") from None
    return keep, well


def build_string(raw: Any, total_depth: float, file: Path | None) -> tuple[list, DrillString]:
    table = check_keys(raw, ("sections",), "string", file)
    rows = table.get("sections")
    if not isinstance(rows, list) or not rows:
        raise CaseError(
            "required: [[string.sections]] tables, from the bit up",
            key="string.sections",
            file=file,
        )
    keep, sections = [], []
    for i, row in enumerate(rows):
        where = f"string.sections[{i}]"
        d = checked_table(row, STRING_SECTION, where, file)
        top = i == len(rows) - 1
        if d["length"] is None:
            if not top:
                raise CaseError(
                    "required key missing (only the top section may omit it)",
                    key=f"{where}.length",
                    file=file,
                )
            d["length"] = total_depth - sum(s.length for s in sections)
            if d["length"] <= 0:
                raise CaseError(
                    "sections below the top are longer than the well",
                    key="string.sections",
                    file=file,
                )
        keep.append(
            {
                k: v
                for k, v in d.items()
                if v is not None and not (top and k == "length" and "length" not in row)
            }
        )
        try:
            if d["linear_mass"] is None:
                if d["density"] is None:
                    raise CaseError("give linear_mass or density", key=f"{where}.linear_mass")
                args = {k: v for k, v in d.items() if k != "linear_mass"}
                sections.append(Section.from_density(**args))
            else:
                if d["density"] is None:
                    d.pop("density")
                sections.append(Section(**d))
        except CaseError as exc:
            raise exc.with_context(file=file) from None
        except ValueError as exc:
            raise CaseError(str(exc), key=where, file=file) from None
    string = DrillString(tuple(sections))
    if string.bottom_length >= total_depth:
        raise CaseError(
            f"sections below the top ({string.bottom_length:g} m) do not fit in "
            f"the well ({total_depth:g} m)",
            key="string.sections",
            file=file,
        )
    return keep, string.fitted(total_depth)


def oscillator_drive(
    d: dict[str, Any], raw_pump: Any, mud_density: float, file: Path | None
) -> tuple[Pump | None, dict[str, Any]]:
    """Frequency and force amplitude: given in ``[oscillator]``, or from ``[pump]``.

    With a pump the tool's rating turns the flow rate into f and F_0
    (:func:`aotsim.case.oscillator.pump_excitation`); giving them as well is an
    error (they are then not independent knobs).
    """
    from aotsim.case.oscillator import pump_excitation

    if raw_pump is None:
        for k in ("force_amplitude", "frequency"):
            if d[k] is None:
                raise CaseError(
                    "required key missing (or give a [pump] table and the tool's rating)",
                    key=f"oscillator.{k}",
                    file=file,
                )
        return None, d
    pump = Pump(**checked_table(raw_pump, TABLES["pump"], "pump", file))
    for k in ("force_amplitude", "frequency"):
        if d[k] is not None:
            raise CaseError(
                "set by the [pump] flow rate through the tool's rating; remove it or the "
                "[pump] table",
                key=f"oscillator.{k}",
                file=file,
            )
    for k in PUMP_RATING:
        if d[k] is None:
            raise CaseError(
                "required with a [pump] table (the tool's rating: piston_area, rated_flow, "
                "rated_frequency, rated_pressure_drop)",
                key=f"oscillator.{k}",
                file=file,
            )
    f, _dp, f0 = pump_excitation(
        pump.flow_rate,
        mud_density,
        **{k: d[k] for k in PUMP_RATING},
        rated_density=d["rated_density"],
    )
    return pump, {**d, "frequency": f, "force_amplitude": f0}


def build_fluids(raw: Any, base: dict[str, Any], file: Path | None) -> dict[str, dict]:
    """Validate ``[fluids.NAME]`` tables: per-fluid values over the base ``[fluid]``.

    A lab fluid name (``WBM``, ``OBM`` ...) maps to the properties the solver
    uses when it runs that fluid's friction parameters (see :meth:`Case.for_fluid`).
    """
    if not isinstance(raw, Mapping):
        raise CaseError(f"expected a table of fluid tables, got {raw!r}", key="fluids", file=file)
    out: dict[str, dict] = {}
    for name, table in raw.items():
        where = f"fluids.{name}"
        given = check_keys(table, TABLES["fluid"], where, file)
        d = {
            k: checked_value(spec, given.get(k), f"{where}.{k}", file) if k in given else None
            for k, spec in TABLES["fluid"].items()
        }
        d = {k: v for k, v in d.items() if v is not None}
        merged = {**base, **d}
        if "viscosity" in d and "shear_coefficient" not in d:
            merged.pop("shear_coefficient", None)
        if "shear_coefficient" in d and "viscosity" not in d:
            merged.pop("viscosity", None)
        try:
            Fluid(**merged)
        except ValueError as exc:
            raise CaseError(str(exc), key=where, file=file) from None
        out[str(name)] = d
    return out
