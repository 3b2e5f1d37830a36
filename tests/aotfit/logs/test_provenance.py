"""Log.provenance and Log.warnings: read-only, picklable, plain JSON in describe()."""

from __future__ import annotations

import json
import pickle

import pytest

from aotfit import synth
from aotfit.logs import Log, ReadOptions


def _flipped() -> Log:
    log = synth.shaker("coulomb", {"mu_c": 0.3}, duration=0.5)
    columns = {**log.columns, "friction_force": -log.friction}
    return Log.from_arrays("shaker", columns, meta=dict(log.meta))


def test_provenance_is_read_only() -> None:
    log = _flipped()
    with pytest.raises(TypeError):
        log.provenance["sign"] = {}  # type: ignore[index]
    with pytest.raises(TypeError):
        log.provenance["sign"]["flipped"] = False  # type: ignore[index]
    assert isinstance(log.warnings, tuple)


def test_provenance_pickles_and_describes_as_plain_json() -> None:
    log = _flipped()
    again = pickle.loads(pickle.dumps(log))
    assert again.provenance == log.provenance and again.warnings == log.warnings
    described = log.describe()
    assert type(described["provenance"]["sign"]) is dict
    doc = json.loads(json.dumps(described))
    assert doc["provenance"]["sign"]["flipped"] is True
    assert doc["provenance"]["columns"]["friction_force"] == "friction_force"
    assert doc["warnings"] == list(log.warnings)


def test_from_arrays_records_options() -> None:
    log = synth.shaker("coulomb", {"mu_c": 0.3}, duration=0.5, normal_column=False)
    again = Log.from_arrays(
        "shaker", dict(log.columns), meta=dict(log.meta), options=ReadOptions(normal_load="2 N")
    )
    assert again.provenance["normal_force"] == {"source": "option", "value_N": 2.0}
    assert again.provenance["profile"] is None
