"""JSON for the command lines: one definition of how results become strict JSON.

Non-finite floats become ``null`` (strict JSON has no NaN or infinity), numpy
scalars become Python numbers, tuples become lists, keys become strings.
"""

from __future__ import annotations

import json
import math
from typing import Any


def jsonable(obj: Any) -> Any:
    """A copy of ``obj`` that :func:`json.dumps` accepts with ``allow_nan=False``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "item") and callable(obj.item) and not isinstance(obj, (str, bytes)):
        return jsonable(obj.item())  # numpy scalars
    return obj


def dumps(obj: Any) -> str:
    """Indented strict JSON text of ``obj`` (one object, no trailing newline)."""
    return json.dumps(jsonable(obj), indent=2, allow_nan=False, ensure_ascii=False)
