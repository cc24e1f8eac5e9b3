"""Errors that reach the user as one clear line, and the checks that raise them."""
from __future__ import annotations

import math


class IntrudemError(Exception):
    """Invalid input or an impossible request; the message says what and how to fix it.

    Not a ValueError: a reader's `except ValueError` (a library's parse error) must not
    swallow our own message and report it as something else."""


class SimulationError(RuntimeError):
    """A run that became unphysical (non-finite values, excessive overlap)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM at a point where nothing could be saved; the message says what
    was lost. A KeyboardInterrupt, so that code that stops on Ctrl-C stops on it too."""


def check_positive(name: str, value, unit: str = "") -> float:
    """`value` as a float when it is a finite number > 0; IntrudemError naming `name`
    (and the unit, e.g. 'm' or 'px/m') otherwise."""
    if not is_positive(value):
        raise IntrudemError(f"{name} must be finite and > 0{' ' + unit if unit else ''}, "
                            f"got {value!r}")
    return float(value)


def check_range(name: str, value, low: float = 0.0, high: float = math.inf,
                unit: str = "") -> float:
    """`value` as a float when it is a finite number with low <= value < high;
    IntrudemError naming `name` (and the unit) otherwise."""
    number = as_number(value)
    if not (math.isfinite(number) and low <= number < high):
        bound = f"< {high:g}" if math.isfinite(high) else ""
        raise IntrudemError(f"{name} must be finite and >= {low:g}"
                            f"{' and ' + bound if bound else ''}"
                            f"{' ' + unit if unit else ''}, got {value!r}")
    return number


GRID_POINTS = 10**8  # 0.8 GB a float64 field: beyond it a request is a mistyped option


def check_grid(name: str, points: float, hint: str) -> None:
    """IntrudemError when a grid, image or binning `name` would hold more than
    GRID_POINTS points (`points` a float: inf and NaN are refused too); `hint` says which
    option to change."""
    if not points <= GRID_POINTS:
        raise IntrudemError(f"{name} would hold {points:.3g} points (at most "
                            f"{GRID_POINTS:.0e}): {hint}")


def is_positive(value) -> bool:
    """True for a finite real number > 0; False for anything else (None, NaN, a bool,
    a string)."""
    number = as_number(value)
    return math.isfinite(number) and number > 0


def as_number(value) -> float:
    """value as a float, NaN for anything that is not a real number (None, a bool, a
    string: float() would take "1" and True)."""
    if isinstance(value, (bool, str, bytes)):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def first_line(err: BaseException) -> str:
    """The first line of a library's error message (some span a paragraph), for the one
    line a user sees."""
    return (str(err).strip().splitlines() or [type(err).__name__])[0].rstrip(".")
