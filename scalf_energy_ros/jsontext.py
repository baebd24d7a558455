"""Strict JSON for other tools: NaN and infinities are written as null."""
from __future__ import annotations

import json
import math


def clean(obj):
    """``obj`` with every non-finite float replaced by None (tuples become lists)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    return obj


def dumps(obj) -> str:
    """Strict, indented JSON text of ``obj`` (no trailing newline)."""
    return json.dumps(clean(obj), indent=2, allow_nan=False)
