"""A fresh clone on a machine that never held this repository must install and pass.

Three leaks make a clone break elsewhere while everything works on the machine that made
the commit, so CI on that machine cannot see them:

* a tracked symbolic link (``.venv`` pointing into another checkout: ``python3 -m venv
  .venv`` then fails with "File exists");
* a tracked file that ``.gitignore`` ignores (the ignore rule and the index disagree:
  ``.venv/`` does not match a link, which git sees as a file);
* an absolute path of the machine in a tracked text file
  (``<the checkout>/datasets/...``, written out):
  golden and bundled files carry paths relative to the repository.

Outside a git checkout (an unpacked sdist) the tracked files are not known: the checks
that need git say so and are skipped, the others walk the folder.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# The repository's own top-level folders: an absolute path ending in one of them is a
# path of some machine's checkout (a home folder's clone, then ``datasets/...``).
TOP_FOLDERS = ("aotfit", "aotsim", "datasets", "docs", "examples", "scripts", "tests")

# ``/a/b/<top>/`` or ``C:\a\<top>\``, not inside a URL (``https://host/x/tests/``) nor
# after ``..``, ``~`` or a word character (``../datasets/``, ``x/docs/``: relative).
ABSOLUTE = re.compile(
    r"(?<![\w.:/~\\-])(?:/|[A-Za-z]:\\)(?:[\w.-]+[/\\])+?(?:" + "|".join(TOP_FOLDERS) + r")[/\\]"
)

# folders a walk outside git leaves out: made by runs (.gitignore), never distributed
NOT_SOURCE = {
    ".git",
    ".venv",
    "__pycache__",
    ".pytest_cache",
    ".hypothesis",
    "build",
    "demo-out",
    "realdata-out",
}


def _in_git_checkout() -> bool:
    if shutil.which("git") is None:
        return False
    res = subprocess.run(
        ["git", "rev-parse", "--show-toplevel"], cwd=ROOT, capture_output=True, text=True
    )
    return res.returncode == 0 and Path(res.stdout.strip()).resolve() == ROOT


IN_GIT = _in_git_checkout()
needs_git = pytest.mark.skipif(
    not IN_GIT, reason=f"{ROOT} is not a git checkout: the tracked files are not known here"
)


def _git(*args: str) -> list[str]:
    res = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True)
    return [line for line in res.stdout.split("\0" if "-z" in args else "\n") if line]


def _files() -> list[Path]:
    """The tracked files in a checkout, every file under the root otherwise."""
    if IN_GIT:
        return [ROOT / p for p in _git("ls-files", "-z")]
    out = []
    for folder, dirs, names in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in NOT_SOURCE and not d.endswith(".egg-info")]
        out += [Path(folder) / n for n in names]
    return out


def absolute_paths(text: str) -> list[str]:
    """The absolute paths into a folder named like one of the repository's own."""
    return [m.group(0) for m in ABSOLUTE.finditer(text)]


def test_the_pattern_finds_machine_paths_and_nothing_relative():
    # written in two pieces, so that this file does not hold what it looks for
    posix, windows = "/home/kb/wt-field/" + "datasets/", "C:\\Users\\kb\\aotkit\\" + "tests\\"
    found = absolute_paths(f'"path": "{posix}logs/a.csv" and {windows}x.py')
    assert found == [posix, windows]
    relative = (
        "../shared/realdata/x.txt datasets/logs/a.csv ../datasets/wells/ ~/aotkit/docs/ "
        "https://github.com/owner/repo/blob/main/tests/test_x.py  src/aotfit/cli.py"
    )
    assert absolute_paths(relative) == []


def test_no_symbolic_link_is_part_of_the_repository():
    if IN_GIT:
        links = [line.split("\t", 1)[1] for line in _git("ls-files", "-s")
                 if line.startswith("120000 ")]  # fmt: skip
    else:
        links = [str(p.relative_to(ROOT)) for p in _files() if p.is_symlink()]
    assert links == [], (
        f"the repository holds symbolic links {links}: a clone on another machine gets links "
        "to folders it does not have (git rm --cached them)"
    )


@needs_git
def test_nothing_tracked_is_ignored():
    ignored = _git("ls-files", "-ci", "--exclude-standard")
    assert ignored == [], f"git tracks files that .gitignore ignores: {ignored}"


@needs_git
def test_a_venv_in_any_form_is_ignored():
    # a folder, a file or a link named .venv: the README's `python3 -m venv .venv` makes one
    res = subprocess.run(
        ["git", "check-ignore", "-q", "--no-index", ".venv"], cwd=ROOT, capture_output=True
    )
    assert res.returncode == 0, (
        ".gitignore must ignore '.venv' (no trailing slash: a link is a file)"
    )


def test_no_tracked_text_holds_an_absolute_path_of_a_checkout():
    leaks = []
    for path in _files():
        if path.is_symlink() or not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data[:8192]:  # binary: a database, an image
            continue
        for line_no, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
            for hit in absolute_paths(line):
                leaks.append(f"{path.relative_to(ROOT)}:{line_no}: {hit}")
    assert leaks == [], (
        f"{len(leaks)} absolute paths of some machine's checkout (use paths relative to the "
        "repository):\n" + "\n".join(leaks[:20])
    )
