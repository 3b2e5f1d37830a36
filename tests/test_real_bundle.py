"""The published real files bundled in datasets/real/ are the files as published.

They are read by tests, examples and docs on every machine, so a copy that drifted from
the published bytes (an editor's end-of-line conversion, a hand edit) would quietly test
something nobody measured. Each file is checked against the SHA-256 recorded in
datasets/real/README.md everywhere, and byte for byte against ``../shared/realdata/``
where that folder sits beside the checkout (the project's CI has it; a user's machine
does not, and there the recorded hash is the reference).
"""

from __future__ import annotations

import hashlib
import re
import pytest

from tests.realfiles import BUNDLE, SHARED

# each data file and the licence notice that must travel with it
FILES = {
    "frictionmodels_test_data_2.txt": "LICENSE-FrictionModels.jl.txt",
    "velstep3_TR2_exp013_sepiolite.txt": "LICENSE-steadystate.txt",
}
ALL = sorted([*FILES, *FILES.values()])


def _recorded_hashes() -> dict[str, str]:
    """The README's table: ``| `name` | bytes | `sha256` |``."""
    text = (BUNDLE / "README.md").read_text(encoding="utf-8")
    return dict(re.findall(r"^\| `([^`]+)` \| [\d ]+ \| `([0-9a-f]{64})` \|$", text, re.M))


def test_every_file_has_its_licence_and_a_recorded_hash():
    assert sorted(p.name for p in BUNDLE.glob("*.txt")) == ALL
    for licence in FILES.values():
        text = (BUNDLE / licence).read_text(encoding="utf-8")
        assert text.startswith("MIT License") and "Permission is hereby granted" in text
    assert sorted(_recorded_hashes()) == ALL


@pytest.mark.parametrize("name", ALL)
def test_bundled_file_is_the_published_file(name):
    data = (BUNDLE / name).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    assert digest == _recorded_hashes()[name], f"datasets/real/{name} is not the published file"
    # where the project's copy sits beside the checkout (CI), the two are the same bytes
    shared = SHARED / name
    if shared.exists():
        assert data == shared.read_bytes(), f"datasets/real/{name} differs from {shared}"
