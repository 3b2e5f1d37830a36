"""The exchange format: the pydantic models, their one-line errors, the JSON Schema, level_kind."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import jsonschema
import pytest

from aotfit.db import Database, json_schema
from aotfit.db.validate import check_fit
from aotfit.errors import DatabaseError
from tests.aotfit.dbcases import DATA, log_desc, make_fit, populate

ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------ the schema


def test_schema_is_valid_json_schema_and_accepts_real_exports() -> None:
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for name in ("v1_export.json", "v1_export_all.json"):
        doc = json.loads((DATA / name).read_text())
        jsonschema.validate(doc, schema)  # NaN/-Infinity are Python floats: numbers


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d["sets"][0].pop("params"),
        lambda d: d["sets"][0]["params"]["mu_c"].update(value="0.2"),
        lambda d: d["sets"][0].update(steel="G105/X"),
        lambda d: d["sets"][0].update(level_kind="newtons"),
        lambda d: d["sets"][0]["provenance"]["logs"][0].update(sha256="zz"),
        lambda d: d.update(format="other"),
    ],
)
def test_schema_and_import_reject_the_same_documents(change, tmp_path: Path) -> None:
    doc = json.loads((DATA / "v1_export.json").read_text())
    change(doc)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, json_schema())
    with Database(tmp_path / "x.sqlite") as d, pytest.raises(DatabaseError):
        d.import_export(json.dumps(doc))


def test_published_schema_is_the_generated_one() -> None:
    """docs/database.md carries the schema (regenerate: python scripts/make_db_docs.py)."""
    code = (
        "import sys; sys.path.insert(0, 'scripts'); import make_db_docs; "
        "sys.stdout.write(make_db_docs.render(make_db_docs.PAGE.read_text(encoding='utf-8')))"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    page = (ROOT / "docs" / "database.md").read_text(encoding="utf-8")
    assert page == res.stdout, "docs/database.md is stale: run python scripts/make_db_docs.py"


def test_db_schema_command_prints_exactly_the_schema() -> None:
    from click.testing import CliRunner

    from aotfit.cli import main

    for args in (["db", "schema", "--json"], ["db", "schema"]):
        res = CliRunner().invoke(main, args)
        assert res.exit_code == 0, res.output
        assert json.loads(res.stdout) == json_schema()  # one JSON object, nothing else


# ------------------------------------------------------------- one-line errors


@pytest.mark.parametrize(
    "change,message",
    [
        (
            lambda f: f["params"]["mu_c"].update(value=True),
            r"\.params\.mu_c\.value: expected a number, got True$",
        ),
        (
            lambda f: f["params"].update({"a.b": {"value": "x"}}),
            r"\.params\['a\.b'\]\.value: expected a number, got 'x'$",
        ),
        (
            lambda f: f["params"].clear(),
            r"^fit_dict\.params: expected a non-empty object of parameters$",
        ),
        (lambda f: f.update(seed=1.5), r"^fit_dict\.seed: expected an integer, got 1\.5$"),
        (
            lambda f: f.update(seed=2**70),
            r"^fit_dict\.seed: expected an integer that fits in 64 bits",
        ),
        (
            lambda f: f.update(success="yes"),
            r"^fit_dict\.success: expected true or false, got 'yes'$",
        ),
        (
            lambda f: f.update(warnings="careful"),
            r"^fit_dict\.warnings: expected a list, got 'careful'$",
        ),
        (
            lambda f: f.update(level_kind="N"),
            r"^fit_dict\.level_kind: expected 'coefficient' or 'force', got 'N'$",
        ),
        (
            lambda f: f["covariance"]["matrix"].pop(),
            r"^fit_dict\.covariance\.matrix: expected a list of 3 rows$",
        ),
        (
            lambda f: f["correlation"]["matrix"][1].pop(),
            r"^fit_dict\.correlation\.matrix\[1\]: expected a row of 3 numbers$",
        ),
        (lambda f: f.update(model=" "), r"^fit_dict\.model: expected a non-empty string, got ' '$"),
        (
            lambda f: f["logs"][0].update(replicate="1"),
            r"^fit_dict\.logs\[0\]\.replicate: expected an integer, got '1'$",
        ),
        (
            lambda f: f["logs"].append(dict(f["logs"][0])),
            r"^fit_dict\.logs: the same log \(sha256\) is listed twice$",
        ),
        (
            lambda f: f.update(options=[1] * 100),
            r"^fit_dict\.options: expected an object, got \[1, 1, .{30,60}…$",
        ),
    ],
)
def test_fit_errors_name_the_field_in_one_line(change, message: str) -> None:
    fit = make_fit([log_desc("a")])
    change(fit)
    with pytest.raises(DatabaseError, match=message) as err:
        check_fit(fit)
    assert "\n" not in str(err.value)


def test_numbers_keep_their_type() -> None:
    """Validation never turns an int into a float: the stored text (and export) stays as given."""
    fit = make_fit([log_desc("a")])
    fit["params"]["mu_c"]["value"] = 1
    fit["metrics"]["n"] = 1200
    checked = check_fit(fit)
    assert type(checked["params"]["mu_c"]["value"]) is int and type(checked["metrics"]["n"]) is int


# ------------------------------------------------------------------ level_kind


class _ForceFit:
    """A FitResult-like object whose levels are forces (no normal force known)."""

    level_kind = "force"

    def __init__(self, d: dict) -> None:
        self._d = d

    def to_dict(self) -> dict:
        return copy.deepcopy(self._d)


def test_level_kind_is_stored_listed_exported_and_imported(
    new_target: Callable[[], str],
) -> None:
    with Database(new_target()) as d:
        populate(d)
        coefficient_only = d.export(all_fits=True)
        a = log_desc("force-log", steel="S135")
        force_id = d.record_fit(_ForceFit(make_fit([a], model="coulomb")), [a])
        assert d.get_fit(force_id)["level_kind"] == "force"
        assert d.get_fit(1)["level_kind"] == "coefficient"
        kinds = {f["id"]: f["level_kind"] for f in d.list_fits()}
        assert kinds == {1: "coefficient", 2: "coefficient", 3: "coefficient", 4: "coefficient",
                         force_id: "force"}  # fmt: skip
        text = d.export(all_fits=True)
    assert '"level_kind"' not in coefficient_only  # coefficient fits: the key is left out
    sets = json.loads(text)["sets"]
    assert [s.get("level_kind") for s in sets if s["model"] == "coulomb"] == ["force"]
    assert all("level_kind" not in s for s in sets if s["model"] != "coulomb")
    with Database(new_target()) as other:
        ids = other.import_export(text)
        imported = [other.get_fit(i) for i in ids]
        assert len(imported) == len(sets)
        # the force fit comes back a force fit, every other one a coefficient fit
        assert [f["level_kind"] for f in imported] == [
            "force" if f["model"] == "coulomb" else "coefficient" for f in imported
        ]
        assert sum(f["model"] == "coulomb" for f in imported) == 1
        assert other.export(all_fits=True) == text
        bad = json.loads(text)
        bad["sets"][0]["level_kind"] = "newtons"
        with pytest.raises(
            DatabaseError,
            match=r"^<export text>: sets\[0\]\.level_kind: expected 'coefficient' or 'force', "
            r"got 'newtons'$",
        ):
            other.import_export(json.dumps(bad))


def test_level_kind_of_a_fit_dict_wins_over_the_default(target: str) -> None:
    with Database(target) as d:
        a = log_desc("a")
        fid = d.record_fit({**make_fit([a]), "level_kind": "force"}, [a])
        assert d.get_fit(fid)["level_kind"] == "force"
        assert "level_kind" not in d.get_fit(fid)["logs"][0]
