"""Errors that reach the user as one clear line."""


class IntrudemError(ValueError):
    """Invalid input or an impossible request; the message says what and how to fix it."""


class SimulationError(RuntimeError):
    """A run that became unphysical (non-finite values, excessive overlap)."""
