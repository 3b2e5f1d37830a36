"""Read tribometer, shaker-rig and friction-curve CSV logs into SI arrays.

A log is a CSV file: ``# key: value`` metadata lines, one header line whose
names carry their unit in square brackets or parentheses, then numeric rows. A
rig *profile* (:func:`load_profile`) or a column map in :class:`ReadOptions`
places vendor headers the known-names table does not. Everything is
converted to SI once, on reading; the rest of aotfit only sees :class:`Log`.
The file format, the alias table, the velocity differentiator and the sign
rule are described in ``docs/log-format.md``.

Every problem with the input raises :class:`aotfit.errors.LogFormatError`
with a message of the form ``path:LINE: column 'name': expected ..., got ...``.

Package layout (one job per module, imported in this order, no cycles):
``names`` (tables), ``frozen`` (read-only dicts), ``units`` (pint), ``velocity``
(differentiator), ``sign`` (positive-work share, the ``auto`` rule), ``profiles``
(rig profiles), ``options`` (:class:`ReadOptions`), ``rules`` (kind, required
columns, row, sign and normal-force rules), ``header`` and ``meta`` (header cells,
metadata lines), ``log`` (the :class:`Log` dataclass), ``parse`` (file text),
``read`` (public readers), ``write`` (:func:`format_log`).
"""

from aotfit.logs.log import Log
from aotfit.logs.names import CANONICAL_COLUMNS, KINDS
from aotfit.logs.names import _canonical_name as _canonical_name  # tests use it
from aotfit.logs.options import ReadOptions
from aotfit.logs.profiles import Profile, load_profile
from aotfit.logs.read import parse_log_text, read_log, read_logs
from aotfit.logs.velocity import _shortest_stroke as _shortest_stroke  # tests use it
from aotfit.logs.velocity import _window as _window  # tests use it
from aotfit.logs.sign import positive_work_share
from aotfit.logs.velocity import derive_velocity
from aotfit.logs.write import format_log

__all__ = [
    "CANONICAL_COLUMNS",
    "KINDS",
    "Log",
    "Profile",
    "ReadOptions",
    "derive_velocity",
    "format_log",
    "load_profile",
    "parse_log_text",
    "positive_work_share",
    "read_log",
    "read_logs",
]
