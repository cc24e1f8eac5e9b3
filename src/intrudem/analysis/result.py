"""What the result classes of the analyses share: `to_dict()` (JSON-able, NaN as None),
`units()` (the unit of each key) and `mean` over frames."""
from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np


def clean(value):
    """JSON-able: NaN and inf become None, arrays lists, NumPy scalars Python ones."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return value.to_dict()
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [clean(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    return value


def nan_mean(values) -> float:
    """Mean over the finite values (NaN when there are none, without a warning)."""
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    return float(values[ok].mean()) if ok.any() else math.nan


class Result:
    """Mixin of the result dataclasses. UNITS: the unit of each field ("1": a ratio,
    "count": a number of things); fields left out of to_dict are listed in HIDDEN."""

    UNITS: ClassVar[dict[str, str]] = {}
    HIDDEN: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict:
        """The fields as a JSON-able dict (NaN as None)."""
        return clean({f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                      if f.name not in self.HIDDEN})

    @classmethod
    def units(cls) -> dict[str, str]:
        return dict(cls.UNITS)

    @classmethod
    def mean(cls, results: list):
        """Field-wise mean over the finite values of several results (one per frame):
        scalars and arrays (element-wise) alike; all NaN for an empty list."""
        out = {}
        for f in dataclasses.fields(cls):
            values = [getattr(r, f.name) for r in results]
            if not values:
                out[f.name] = math.nan
            elif np.ndim(values[0]):
                a = np.array(values, dtype=float)
                ok = np.isfinite(a)
                out[f.name] = np.where(ok.any(0), np.where(ok, a, 0).sum(0)
                                       / np.maximum(ok.sum(0), 1), np.nan)
            else:
                out[f.name] = nan_mean(values)
        return cls(**out)
