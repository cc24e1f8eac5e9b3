"""Errors that reach the user as one clear line."""


class IntrudemError(ValueError):
    """Invalid input or an impossible request; the message says what and how to fix it."""


class SimulationError(RuntimeError):
    """A run that became unphysical (non-finite values, excessive overlap)."""


def first_line(err: BaseException) -> str:
    """The first line of a library's error message (some span a paragraph), for the one
    line a user sees."""
    return (str(err).strip().splitlines() or [type(err).__name__])[0].rstrip(".")
