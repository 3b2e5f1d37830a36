"""Wall friction for the solver: an aotfit parameter set carried from the lab to the wall.

A fitted parameter set describes one *lab contact* (a specimen pressed with a
normal force N_lab against a rock sample). The solver needs the friction per
node of a drill string lying on the borehole wall with a contact force
N_node = N·ℓ (N per length, ℓ the node's length). The scaling rule:

* the dimensionless parameters are kept: ``mu_c``, ``mu_s``, ``delta`` and the
  Stribeck velocity ``v_s`` (a velocity, independent of the load), and the
  Dahl shape exponent ``alpha``;
* the *pre-sliding distance* L/sigma0 is kept (the micro-slip before gross
  sliding is a property of the surfaces, not of the load), so with the level
  L = mu·N the stiffness scales with the contact force:
  ``sigma0_node = sigma0_lab · N_node / N_lab``; the LuGre damping ``sigma1``
  and the viscous coefficient ``c_v`` scale the same way (both are force per
  velocity of a contact whose size grows with the load).

The assumption behind it: the wall contact behaves like many lab contacts in
parallel (friction proportional to load, Amontons), so every force-like
parameter is proportional to the normal force. It is not true for Hertzian
contacts whose stiffness grows like N^(1/3); fits with ``load_exponent`` are
therefore refused.

``N_lab`` is the reference normal force of the fit (``constants.n_ref`` of the
fit, stored with the parameter set). Sets fitted to friction *coefficients*
(``target = "coefficient"``) carry force-like parameters per newton already and
need no reference. In the case file's ``[friction]`` table, force-like
parameters are likewise given per newton of contact force (sigma0 in 1/m).

Terms: ``coulomb`` / ``stribeck`` levels, ``dahl`` / ``lugre`` dynamics with one
state per node, ``viscous``. ``offset`` (a sensor bias of the lab rig) is
dropped; so is ``replicate`` (a nuisance term of a joint fit of several logs:
one level factor per log, mean 1; the wall gets the mean replicate, factor 1,
and its ``rep_*`` parameters are ignored). ``asymmetry``, ``drift``,
``rate_state`` and ``load_exponent`` have no wall meaning in this solver and
are refused with a :class:`CaseError`.

A set exported from a fit with no known normal force carries
``"level_kind": "force"``: its levels are forces in N, not friction
coefficients, and it is refused for the wall with one line naming the set and
how to refit it (absent ``level_kind`` means ``"coefficient"``).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Mapping

from aotsim.errors import CaseError

__all__ = [
    "WallFriction",
    "from_parameter_set",
    "from_case_friction",
    "load_params_file",
    "set_label",
    "LEVELS",
    "DYNAMICS",
    "WALL_DROPPED",
]

LEVELS = {"coulomb": 0, "stribeck": 1}
DYNAMICS = {None: 0, "dahl": 1, "lugre": 2}
_DROPPED = ("offset",)
#: nuisance terms of a joint lab fit, dropped before the spec is parsed (the field
#: uses the mean replicate); their parameters (rep_1 … rep_{G-1}) are ignored
_NUISANCE = ("replicate",)
#: every term of a lab fit that the wall does not see
WALL_DROPPED = _DROPPED + _NUISANCE
_NUISANCE_PARAM = "rep_"
_REFUSED = ("asymmetry", "drift", "rate_state", "load_exponent")


@dataclass(frozen=True)
class WallFriction:
    """Friction law at the wall, per node (see the module docstring for the scaling).

    Attributes
    ----------
    model : str
        Canonical aotfit spec of the law actually simulated (dropped terms removed).
    mu_c, mu_s, v_s, delta : float
        Level parameters [-, -, m/s, -]; Coulomb has ``mu_s = mu_c``.
    alpha : float
        Dahl shape exponent [-].
    sigma0_per_n : float
        Pre-sliding stiffness per newton of contact force [1/m] (= 1 / pre-sliding
        distance at mu = 1); node stiffness = sigma0_per_n · N_node.
    sigma1_per_n : float
        LuGre bristle damping per newton of contact force [s/m].
    c_v_per_n : float
        Viscous friction coefficient per newton of contact force [s/m].
    source : str
        Where the parameters came from (for the result's ``params_source``).
    notes : tuple of str
        Terms dropped, reference load used.
    """

    model: str = "coulomb"
    mu_c: float = 0.25
    mu_s: float = 0.25
    v_s: float = 1e-3
    delta: float = 1.0
    alpha: float = 1.0
    sigma0_per_n: float = 0.0
    sigma1_per_n: float = 0.0
    c_v_per_n: float = 0.0
    source: str = "default"
    notes: tuple[str, ...] = ()

    @property
    def level_id(self) -> int:
        """0 Coulomb, 1 Stribeck."""
        return 1 if "stribeck" in self.model.split("+") else 0

    @property
    def dynamics_id(self) -> int:
        """0 static (stick/slip update), 1 Dahl, 2 LuGre."""
        terms = self.model.split("+")
        return 1 if "dahl" in terms else (2 if "lugre" in terms else 0)

    @property
    def static_coefficient(self) -> float:
        """Level coefficient at rest, mu(0) [-]."""
        return self.mu_s if self.level_id == 1 else self.mu_c

    def to_dict(self) -> dict[str, Any]:
        """Plain dict."""
        d = asdict(self)
        d["notes"] = list(self.notes)
        return d


def _value(raw: Any, key: str) -> float:
    v = raw.get("value") if isinstance(raw, Mapping) else raw
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CaseError(f"expected a number or {{'value': number}}, got {raw!r}", key=key)
    return float(v)


def _n_ref(pset: Mapping[str, Any]) -> float | None:
    """Find the lab reference normal force in a set (constants, provenance, extra)."""
    places = [
        pset.get("constants"),
        (pset.get("provenance") or {}).get("constants"),
        ((pset.get("provenance") or {}).get("extra") or {}).get("constants"),
        pset.get("provenance"),
        (pset.get("provenance") or {}).get("extra"),
    ]
    for p in places:
        if isinstance(p, Mapping) and isinstance(p.get("n_ref"), (int, float)):
            return float(p["n_ref"])
    return None


def _build(
    spec: str, values: Mapping[str, float], per_newton_scale: float | None, source: str, key: str
) -> WallFriction:
    """Common builder: ``per_newton_scale`` divides force-like parameters (1/N_lab)."""
    from aotfit.models import parse_spec

    terms = [t.strip() for t in str(spec).split("+")]
    nuisance = [t for t in terms if t in _NUISANCE]
    if nuisance:
        spec = "+".join(t for t in terms if t not in _NUISANCE)
        values = {k: v for k, v in values.items() if not k.startswith(_NUISANCE_PARAM)}
    try:
        model = parse_spec(spec)
    except Exception as exc:  # ModelSpecError and friends
        raise CaseError(f"bad friction model {spec!r}: {exc}", key=key) from None
    names = [t.name for t in model.terms]
    refused = [n for n in names if n in _REFUSED]
    if refused:
        raise CaseError(
            f"model {model.spec!r}: term(s) {', '.join(refused)} not supported by the "
            "solver (supported: coulomb, stribeck, dahl, lugre, viscous, offset, replicate)",
            key=key,
        )
    unknown = set(values) - set(model.names)
    if unknown:
        raise CaseError(f"model {model.spec!r} has no parameter(s) {sorted(unknown)}", key=key)
    p = model.defaults()
    p.update({k: float(v) for k, v in values.items()})
    notes = []
    kept = [n for n in names if n not in _DROPPED]
    if len(kept) != len(names):
        notes.append("offset dropped (lab sensor bias)")
    if nuisance:
        notes.append("replicate dropped (the wall uses the mean replicate, factor 1)")
    force_like = [n for n in ("sigma0", "sigma1", "c_v") if n in p]
    scale = 1.0
    if force_like and per_newton_scale is None:
        raise CaseError(
            f"model {model.spec!r}: {', '.join(force_like)} are per lab contact and need the lab "
            "normal force n_ref (constants.n_ref of the fit) to be carried to the wall; "
            "add it to the parameter set",
            key=key,
        )
    if per_newton_scale is not None:
        scale = per_newton_scale
    mu_c = p["mu_c"]
    for n in ("mu_c", "mu_s", "v_s", "delta", "sigma0", "sigma1", "c_v", "alpha"):
        if n in p and not (p[n] >= 0 and p[n] == p[n]):
            raise CaseError(f"{n} must be >= 0, got {p[n]!r}", key=f"{key}.{n}")
    if "v_s" in p and p["v_s"] <= 0:
        raise CaseError(f"v_s must be > 0, got {p['v_s']!r}", key=f"{key}.v_s")
    dyn = next((n for n in names if n in ("dahl", "lugre")), None)
    if dyn is not None and p["sigma0"] <= 0:
        raise CaseError("sigma0 must be > 0", key=f"{key}.sigma0")
    return WallFriction(
        model="+".join(kept),
        mu_c=mu_c,
        mu_s=p.get("mu_s", mu_c),
        v_s=p.get("v_s", 1e-3),
        delta=p.get("delta", 1.0),
        alpha=p.get("alpha", 1.0),
        sigma0_per_n=p.get("sigma0", 0.0) * scale,
        sigma1_per_n=p.get("sigma1", 0.0) * scale,
        c_v_per_n=p.get("c_v", 0.0) * scale,
        source=source,
        notes=tuple(notes),
    )


def from_parameter_set(
    pset: Mapping[str, Any], n_ref: float | None = None, source: str | None = None
) -> WallFriction:
    """Wall friction from an aotfit parameter set ``{"model": ..., "params": {...}}``.

    Parameters
    ----------
    pset : mapping
        One set of an ``aotkit-parameter-sets`` export (or any mapping with
        ``model`` and ``params``; values are numbers or ``{"value": x}``).
    n_ref : float, optional
        Lab normal force [N]; default the set's ``constants.n_ref``. Needed only
        when the model has force-like parameters and ``target`` is not
        ``"coefficient"``.
    source : str, optional
        Label for the result (default: the set's combo or "parameter set").
    """
    if not isinstance(pset, Mapping) or "model" not in pset or "params" not in pset:
        raise CaseError("a parameter set needs 'model' and 'params'", key="params")
    params = pset["params"]
    if not isinstance(params, Mapping):
        raise CaseError(f"expected an object, got {params!r}", key="params.params")
    if pset.get("level_kind", "coefficient") == "force":
        raise CaseError(_force_levels_message(pset))
    values = {k: _value(v, f"params.{k}") for k, v in params.items()}
    target = pset.get("target")
    if target == "coefficient":
        scale: float | None = 1.0
    else:
        nr = n_ref if n_ref is not None else _n_ref(pset)
        if nr is not None and not nr > 0:
            raise CaseError(f"n_ref must be > 0, got {nr!r}", key="params.constants.n_ref")
        scale = None if nr is None else 1.0 / nr
    label = source or str(pset.get("combo") or "parameter set")
    wf = _build(str(pset["model"]), values, scale, label, "params.model")
    if scale is not None and target != "coefficient" and wf.sigma0_per_n + wf.c_v_per_n > 0:
        wf = WallFriction(**{**asdict(wf), "notes": (*wf.notes, f"n_ref = {1.0 / scale:g} N")})
    return wf


def set_label(pset: Mapping[str, Any]) -> str:
    """``G105/OBM/shale (fit 12)``: the set's combination and fit id, as far as known."""
    prov = pset.get("provenance") or {}
    fit_id = prov.get("fit_id", pset.get("fit_id", pset.get("id")))
    combo = pset.get("combo") or "(no combination)"
    return f"{combo} (fit {fit_id})" if fit_id is not None else str(combo)


def _force_levels_message(pset: Mapping[str, Any]) -> str:
    return (
        f"parameter set {set_label(pset)} was fitted without a normal force: its levels are "
        f"forces in N, not friction coefficients; refit with aotfit fit ... --model "
        f"{pset.get('model')} --normal-load VALUE"
    )


def from_case_friction(friction: Any) -> WallFriction:
    """Wall friction from a case's ``[friction]`` table (force-like parameters per newton)."""
    return _build(friction.model, dict(friction.params), 1.0, "case [friction]", "friction")


def load_params_file(path: str | Path, combo: str | None = None) -> tuple[dict[str, Any], str]:
    """Read a parameter-set JSON file; returns ``(set, source label)``.

    Accepts an ``aotkit-parameter-sets`` export (``combo`` picks the set; a file
    with one set needs none) or a bare ``{"model", "params"}`` object.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CaseError(f"cannot read file ({exc.strerror})", file=p) from None
    except json.JSONDecodeError as exc:
        raise CaseError(f"not valid JSON ({exc.msg})", file=p, line=exc.lineno) from None
    if isinstance(doc, Mapping) and "sets" in doc:
        sets = doc["sets"]
        if not isinstance(sets, list) or not sets:
            raise CaseError("'sets' must be a non-empty list", key="sets", file=p)
        if combo is None:
            if len(sets) != 1:
                combos = ", ".join(str(s.get("combo")) for s in sets)
                raise CaseError(
                    f"file has {len(sets)} sets ({combos}); choose one with --combo",
                    key="sets",
                    file=p,
                )
            chosen = sets[0]
        else:
            match = [s for s in sets if s.get("combo") == combo]
            if not match:
                raise CaseError(f"no set for combo {combo!r}", key="sets", file=p)
            chosen = match[-1]
        return chosen, f"{p.name}:{chosen.get('combo')}"
    if isinstance(doc, Mapping) and "model" in doc and "params" in doc:
        return dict(doc), p.name
    raise CaseError("expected an aotkit-parameter-sets export or {model, params}", file=p)
