"""Ensembles and parameter sweeps on Dask: many beds and many parameter values, each
member an ordinary run folder (docs/ensembles.md). `spec`: the sweep file and manifest;
`cluster`: the Dask graph, its tasks and the client."""
from .cluster import MemberState, run_sweep
from ..config.sweep import MANIFEST, Member, Sweep, from_manifest, load_sweep

__all__ = ["MANIFEST", "Member", "MemberState", "Sweep", "from_manifest", "load_sweep",
           "run_sweep"]
