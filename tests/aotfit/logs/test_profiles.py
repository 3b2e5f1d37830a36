"""Rig profiles: reading and checking the TOML, mapping vendor exports, the shipped examples."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from aotfit.errors import LogFormatError, ProfileError
from aotfit.logs import Profile, ReadOptions, load_profile, parse_log_text, read_log
from tests.aotfit.logs.conftest import PROFILES

UMT = PROFILES / "example_umt.csv"


def _profile(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "rig.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_load_profile_reads_every_key(tmp_path: Path) -> None:
    path = _profile(
        tmp_path,
        'name = "rig A"\nkind = "shaker"\nsign = "flip"\ndelimiter = "tab"\nskip_lines = 2\n'
        '[columns]\nfriction_force = "Fx (N)"\n[units]\ntime = "ms"\n'
        '[meta]\nnormal_load = "500 gf"\nsteel = "G105"\nreplicate = 2\n',
    )
    profile = load_profile(path)
    assert isinstance(profile, Profile)
    assert (profile.name, profile.kind, profile.sign) == ("rig A", "shaker", "flip")
    assert (profile.delimiter, profile.skip_lines) == ("\t", 2)
    assert dict(profile.columns) == {"friction_force": "Fx (N)"}
    assert dict(profile.units) == {"time": "ms"}
    assert profile.meta["normal_load"] == pytest.approx(0.5 * 9.80665)
    assert profile.meta["steel"] == "G105" and profile.meta["replicate"] == 2
    doc = profile.to_dict()
    assert doc["path"] == str(path) and doc["columns"] == {"friction_force": "Fx (N)"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        profile.sign = "auto"  # type: ignore[misc]


def test_profile_defaults(tmp_path: Path) -> None:
    profile = load_profile(_profile(tmp_path, ""))
    assert (profile.name, profile.kind, profile.sign, profile.delimiter) == (
        "rig",
        None,
        "auto",
        None,
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('sign = "flipped"', "key 'sign': expected one of 'auto', 'as-is', 'flip', got 'flipped'"),
        ('kind = "pendulum"', "key 'kind': expected one of"),
        ("colums = {}", "unknown key 'colums': expected one of name, description"),
        ("skip_lines = -1", "key 'skip_lines': expected a whole number >= 0, got -1"),
        ('delimiter = "|"', "key 'delimiter': expected ',', ';'"),
        ('[columns]\nfriction = "Fx"', "key 'columns.friction': expected a canonical column name"),
        ("[columns]\nfriction_force = 3", "key 'columns.friction_force': expected the header"),
        (
            '[columns]\nfriction_force = "Fx"\nnormal_force = "fx"',
            "key 'columns.normal_force': header 'fx' is already mapped by 'columns.friction_force'",
        ),
        ('[units]\ntime = "furlongz"', "key 'units.time': unknown unit 'furlongz'"),
        ('[units]\ntime = "mm"', "key 'units.time': expected a unit of time"),
        ('[meta]\nnormal_load = "5"', "key 'meta.normal_load': expected a number with its unit"),
        ("[meta]\nnormal_load = 5", "key 'meta.normal_load': expected a quantity with its unit"),
        ('[meta]\nnormal_load = "5 kg"', "key 'meta.normal_load': expected a unit of force"),
        ('[meta]\nkind = "shaker"', "key 'meta.kind': expected the kind as the top-level key"),
        ("sign = ", "not valid TOML"),
    ],
)
def test_bad_profile_is_one_line_naming_file_and_key(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = _profile(tmp_path, text + "\n")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and expected in msg and "\n" not in msg
    assert isinstance(info.value, LogFormatError)


def test_missing_profile_file_is_a_profile_error(tmp_path: Path) -> None:
    with pytest.raises(ProfileError, match="cannot read the profile"):
        load_profile(tmp_path / "nope.toml")


def test_vendor_csv_without_profile_names_the_unplaced_columns() -> None:
    with pytest.raises(LogFormatError) as info:
        read_log(UMT)
    msg = str(info.value)
    assert "could not place columns 'Fx (N)', 'Fz (N)'" in msg
    assert "--profile FILE" in msg and "--column CANONICAL=HEADER" in msg
    assert "\n" not in msg


def test_vendor_csv_through_the_shipped_profile() -> None:
    opts = ReadOptions(profile=PROFILES / "example_umt.toml")
    log = read_log(UMT, opts)
    assert log.kind == "tribometer" and log.steel == "52100"
    assert set(log.columns) >= {"time", "position", "friction_force", "normal_force", "velocity"}
    assert float(log.x.max()) == pytest.approx(2.5e-3, rel=0.01)  # Displ in microns
    assert float(log.normal.mean()) == pytest.approx(5.0, rel=0.01)
    prov = log.provenance
    assert prov["profile"] == {
        "path": str(PROFILES / "example_umt.toml"),
        "name": opts.profile.name,
    }
    assert prov["columns"]["friction_force"] == "Fx (N)"
    assert prov["sign"]["flipped"] is True and prov["sign"]["positive_work_share"] > 0.99
    assert prov["normal_force"]["source"] == "column"
    # Fx is recorded against the motion; after the flip the force follows the velocity
    moving = abs(log.v) > 0.5 * abs(log.v).max()
    assert ((log.friction[moving] > 0) == (log.v[moving] > 0)).all()


def test_column_option_does_what_the_profile_does() -> None:
    mapped = ReadOptions(
        columns=["friction_force=Fx (N)", "normal_force='Fz (N)'", "position=Displ(microns)"],
        kind="tribometer",
    )
    by_option = read_log(UMT, mapped)
    by_profile = read_log(UMT, ReadOptions(profile=PROFILES / "example_umt.toml"))
    for name in ("time", "position", "friction_force", "normal_force"):
        assert (by_option.columns[name] == by_profile.columns[name]).all()
    assert by_option.provenance["profile"] is None


def test_column_option_wins_over_the_profile(tmp_path: Path) -> None:
    text = "Time (s),Fx (N),Fy (N),Displ(mm)\n0,1,2,0\n0.1,1,2,1\n0.2,1,2,2\n0.3,-1,-2,1\n"
    path = tmp_path / "run.csv"
    path.write_text(text)
    rig = _profile(tmp_path, '[columns]\nfriction_force = "Fx (N)"\n')
    opts = ReadOptions(profile=rig, columns={"friction_force": "Fy"}, force_sign="as-is")
    log = read_log(path, opts)
    assert log.provenance["columns"]["friction_force"] == "Fy (N)"
    assert log.friction[0] == 2.0


@pytest.mark.parametrize(
    ("columns", "expected"),
    [
        (["friction_force"], "expected CANONICAL=HEADER"),
        (["frict=Fx"], "expected a canonical column name"),
        (["friction_force="], "expected the header cell after '='"),
    ],
)
def test_bad_column_option(columns: list[str], expected: str) -> None:
    with pytest.raises(LogFormatError, match=expected):
        ReadOptions(columns=columns)


def test_mapping_a_header_the_file_lacks_names_both(tmp_path: Path) -> None:
    rig = _profile(tmp_path, '[columns]\nfriction_force = "Fy (N)"\n')
    with pytest.raises(LogFormatError) as info:
        read_log(UMT, ReadOptions(profile=rig))
    msg = str(info.value)
    assert msg.startswith(f"{rig}: key 'columns.friction_force': ")
    assert "has no column 'Fy (N)'" in msg and "'Fx (N)'" in msg


def test_profile_units_delimiter_skip_lines_and_meta(tmp_path: Path) -> None:
    text = "Vendor X export\nOperator: kb\nt;F;N;x\n0;1;5;0\n100;1;5;1\n200;1;5;2\n300;-1;5;1\n"
    path = tmp_path / "x.txt"
    path.write_text(text)
    rig = _profile(
        tmp_path,
        'kind = "tribometer"\ndelimiter = ";"\nskip_lines = 2\n'
        '[columns]\ntime = "t"\nfriction_force = "F"\nnormal_force = "N"\nposition = "x"\n'
        '[units]\ntime = "ms"\nfriction_force = "N"\nnormal_force = "N"\nposition = "mm"\n'
        '[meta]\nrock = "shale"\nnormal_load = "5 N"\n',
    )
    log = read_log(path, ReadOptions(profile=rig))
    assert log.t[1] == pytest.approx(0.1) and log.x[1] == pytest.approx(1e-3)
    assert log.rock == "shale" and log.units["time"] == "ms"
    assert log.provenance["normal_force"]["source"] == "column"


def test_a_files_own_metadata_wins_over_the_profile(tmp_path: Path) -> None:
    rig = _profile(tmp_path, '[meta]\nrock = "shale"\nnormal_load = "5 N"\n')
    text = (
        "# rock: granite\ntime [s],position [mm],friction_force [N]\n"
        "0,0,1\n0.1,1,1\n0.2,2,1\n0.3,1,-1\n0.4,0,-1\n"
    )
    log = parse_log_text(text, options=ReadOptions(profile=rig))
    assert log.rock == "granite"
    assert log.provenance["normal_force"] == {
        "source": "metadata",
        "value_N": 5.0,
        "from": "profile",
    }
    assert log.normal[0] == 5.0


def test_profile_kind_must_agree_with_the_log(tmp_path: Path) -> None:
    rig = _profile(tmp_path, 'kind = "curve"\n')
    with pytest.raises(LogFormatError, match="conflicting kind"):
        read_log(UMT, ReadOptions(profile=rig, columns={"friction_force": "Fx (N)"}))


def test_frictionmodels_profile_reads_the_real_file_as_auto_does(real_file: Path) -> None:
    by_profile = read_log(real_file, ReadOptions(profile=PROFILES / "frictionmodels.toml"))
    by_auto = read_log(real_file)
    assert by_profile.provenance["sign"]["mode"] == "flip"
    assert by_profile.provenance["sign"]["flipped"] and by_auto.provenance["sign"]["flipped"]
    assert (by_profile.friction == by_auto.friction).all()
    assert by_profile.provenance["profile"]["name"].startswith("FrictionModels.jl")
