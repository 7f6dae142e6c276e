"""The values a `dlomimic` command reads: argparse types that check a value's type and range
before it reaches the library (and C++): `seed` (an integer in 0..2^63-1, what every seeded
generator takes), `positive_seconds` (finite, > 0), `positive_float`, `positive_int`, `non_negative_int`,
`non_negative_float`, `finite_float`, `force_band` ("LO,HI" [N]), `distinct_names` (a comma-separated
subset of fixed names). A bad value is a one-line usage error naming the option and
the value (`dlomimic.cli`). What the commands print as JSON is `dlomimic.strict_json.json_text`.
"""
from __future__ import annotations

import argparse
import math

__all__ = ["SEED_MAX", "seed", "positive_seconds", "positive_float", "positive_int", "non_negative_int", "non_negative_float", "finite_float",
           "force_band", "distinct_names"]

#: Largest seed: NumPy's generators take any integer >= 0, the C++ ones a uint64; 2^63 - 1 keeps
#: every seed a signed 64-bit integer too (HDF5 attributes, JSON readers).
SEED_MAX = 2 ** 63 - 1


def _integer(text: str, what: str, valid=lambda value: True) -> int:
    try:
        value = int(text, 10)
    except ValueError:
        value = None
    if value is None or not valid(value):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def _number(text: str, what: str, valid=lambda value: True) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and valid(value)):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in 0..SEED_MAX."""
    return _integer(text, f"an integer seed in 0..{SEED_MAX}", lambda value: 0 <= value <= SEED_MAX)


def positive_int(text: str) -> int:
    """An integer >= 1."""
    return _integer(text, "an integer >= 1", lambda value: value >= 1)


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    return _integer(text, "an integer >= 0", lambda value: value >= 0)


def positive_seconds(text: str) -> float:
    """A duration [s]: finite and > 0."""
    return _number(text, "a finite number of seconds > 0", lambda value: value > 0.0)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    return _number(text, "a finite number > 0", lambda value: value > 0.0)


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    return _number(text, "a finite number >= 0", lambda value: value >= 0.0)


def finite_float(text: str) -> float:
    """Any finite number."""
    return _number(text, "a finite number")


def distinct_names(text: str, choices, what: str) -> list[str]:
    """Comma-separated distinct names among `choices` (at least one); `what` names them in the error."""
    names = [v.strip() for v in text.split(",") if v.strip()]
    if not names or any(n not in choices for n in names) or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"{what} must be distinct values among {','.join(choices)}; got {text!r}")
    return names


def force_band(text: str) -> tuple[float, float]:
    """A force band "LO,HI" [N]: two finite numbers, LO <= HI (e.g. "-10,10")."""
    parts = text.split(",")
    try:
        values = [float(part) for part in parts]
    except ValueError:
        values = []
    if len(values) != 2 or not all(math.isfinite(v) for v in values) or values[0] > values[1]:
        raise argparse.ArgumentTypeError(f"expected LO,HI: two finite forces [N] with LO <= HI, got {text!r}")
    return values[0], values[1]
