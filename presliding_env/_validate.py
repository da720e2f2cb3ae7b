"""Parameter checks shared by every params dataclass: one clear ValueError per bad value."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from typing import Any


def check_range(
    owner: str,
    name: str,
    value: float,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``float(value)`` or raise ValueError naming ``owner.name``, value and range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a real number, got {value!r}") from None
    lo_br = "(" if low_open else "["
    hi_br = ")" if high_open else "]"
    allowed = f"{lo_br}{low:g}, {high:g}{hi_br}" + (f" {unit}" if unit else "")
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name} must be finite, got {v!r}; allowed range {allowed}")
    if v != 0.0 and abs(v) < sys.float_info.min:  # its reciprocal overflows: a LuGre sigma0 of 5e-324 made NaN
        tiny = f"{sys.float_info.min:.3g}"
        raise ValueError(f"{owner}.{name}={v!r} is subnormal (0 < |value| < {tiny}); allowed range {allowed}")
    too_low = v <= low if low_open else v < low
    too_high = v >= high if high_open else v > high
    if too_low or too_high:
        raise ValueError(f"{owner}.{name}={v:g} is out of range; allowed range {allowed}")
    return v


def store(obj: object, name: str, value: object) -> None:
    """Set a field of a frozen dataclass to its checked, converted value (in ``__post_init__``)."""
    object.__setattr__(obj, name, value)


def checked(obj: object, owner: str, name: str, check: Callable[..., object], *args: Any, **kwargs: Any) -> None:
    """``store(obj, name, check(owner, name, obj.name, *args, **kwargs))``: check one field and keep
    the converted value."""
    store(obj, name, check(owner, name, getattr(obj, name), *args, **kwargs))


def check_bool(owner: str, name: str, value: object) -> bool:
    """Return ``value`` if it is True or False (numpy bools too); strings like "no" are errors."""
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return bool(value)
    raise ValueError(f"{owner}.{name} must be True or False, got {value!r}")


def check_choice(owner: str, name: str, value: str, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise ValueError listing them."""
    if value not in choices:
        raise ValueError(f"{owner}.{name}={value!r} is unknown; choose one of {', '.join(map(repr, choices))}")
    return value


def check_int(owner: str, name: str, value: int, low: int, high: int) -> int:
    """Return ``int(value)`` if it is an integer in [low, high]."""
    bad_type = isinstance(value, bool) or not isinstance(value, int | float)
    if bad_type or not math.isfinite(value) or float(value) != int(value):
        raise ValueError(f"{owner}.{name} must be an integer in [{low}, {high}], got {value!r}")
    v = int(value)
    if not low <= v <= high:
        raise ValueError(f"{owner}.{name}={v} is out of range; allowed range [{low}, {high}]")
    return v
