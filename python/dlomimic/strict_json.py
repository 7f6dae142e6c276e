"""Strict JSON (RFC 8259): what every `--json` output and every results file is written as.

`json.dumps` writes NaN and Infinity by default, which strict readers (jq, JavaScript,
most JSON libraries) reject; here a non-finite float becomes null.
"""
from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["json_safe", "json_text"]


def json_safe(value: Any) -> Any:
    """`value` with every non-finite float (NaN, +-Infinity) replaced by None, recursively through
    dicts, lists and tuples; NumPy scalars and arrays become Python numbers and lists."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    return value


def json_text(value: Any, **options: Any) -> str:
    """Strict JSON text of `value` (`json_safe`, then `json.dumps(..., allow_nan=False)`)."""
    return json.dumps(json_safe(value), allow_nan=False, **options)
