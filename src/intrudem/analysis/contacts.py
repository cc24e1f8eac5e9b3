"""The force network and friction mobilisation of one frame's contacts
(docs/model.md#analyses).

A contact table is a `Contacts` (Simulation.contacts() or a run frame's `contacts`): i, j
(a disk, or -1-w for sphero-line w), point, normal, normal_force F_n [N/m],
tangential_force F_t [N/m], mu_star = F_t / (mu F_n). Only contacts that carry a load
(F_n > 0) are counted.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import IntrudemError, check_positive
from ..engine.state import Contacts, body_of
from .bins import check_bins, height_bins
from .result import Result
from ..plots.phases import friction_height_axes
from ..plots.report import force_distribution_axes


def loaded(contacts: Contacts) -> Contacts:
    """The rows of a contact table with F_n > 0."""
    keep = np.asarray(contacts.normal_force) > 0
    return dataclasses.replace(contacts, **{f.name: np.asarray(getattr(contacts, f.name))[keep]
                                            for f in dataclasses.fields(contacts)
                                            if f.name != "wall_names"})


def segments(contacts: Contacts, position: np.ndarray):
    """Force-network segments (C, 2, 2) [m]: from disk i's centre to disk j's centre, or
    to the contact point for a wall or the intruder; and the normal force (C,) [N/m]."""
    c = loaded(contacts)
    i, j = c.i.astype(int), c.j.astype(int)
    a = position[i]
    b = np.where((j >= 0)[:, None], position[np.maximum(j, 0)], c.point)
    return np.stack([a, b], axis=1), c.normal_force


def kinds(contacts: Contacts, wall_names) -> np.ndarray:
    """'bulk' (disk-disk), 'intruder' or 'wall' for each row."""
    j = np.asarray(contacts.j).astype(int)
    names = np.array([body_of(n) for n in wall_names] + ["bulk"])  # intruder:k: intruder
    out = np.where(j >= 0, "bulk", names[np.clip(-1 - j, 0, len(names) - 1)]).astype(object)
    out[(out != "bulk") & (out != "intruder")] = "wall"
    return out


def strong_threshold(contacts: Contacts, strong: float) -> float:
    """The force [N/m] above which a contact is strong: `strong` times the mean F_n of
    the loaded disk-disk contacts (NaN when there are none; 0 when strong is 0, so that
    every loaded contact is strong)."""
    if strong == 0:
        return 0.0
    c = loaded(contacts)
    fn = c.normal_force[np.asarray(c.j) >= 0]
    return strong * float(fn.mean()) if len(fn) else math.nan


def fabric(normal: np.ndarray, weight: np.ndarray | None = None) -> tuple[float, float]:
    """Anisotropy a = 2 (l1 - l2) (0 isotropic, 2 all normals along one axis) and the
    angle [deg] of the major axis from the horizontal, in [0, 180), of the fabric tensor
    sum n n / C of unit normals (C, 2), or sum w n n / sum w with weights w (C,) (e.g.
    F_n [N/m]); (NaN, NaN) without normals or without weight."""
    n = np.asarray(normal)
    if weight is None:
        if not len(n):
            return math.nan, math.nan
        tensor = np.einsum("ca,cb->ab", n, n) / len(n)
    else:
        w = np.asarray(weight, dtype=float)
        total = float(w.sum()) if len(w) else 0.0
        if not total > 0:
            return math.nan, math.nan
        tensor = np.einsum("c,ca,cb->ab", w, n, n) / total
    l, v = np.linalg.eigh(tensor)  # ascending
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1])) % 180.0
    # -1e-17 % 180 rounds to 180.0: the same axis as 0
    return float(2 * (l[1] - l[0])), (0.0 if angle >= 180.0 else angle)


@dataclass
class NetworkResult(Result):
    """Statistics of one frame's contact network (ForceNetwork.compute), or their means
    over frames (NetworkResult.mean)."""

    contacts_bulk: int
    contacts_boundary: int
    coordination: float
    mean_normal_force: float
    strong_fraction: float
    strong_force_share: float
    fabric_anisotropy: float
    fabric_angle: float
    fn_histogram: np.ndarray        # (bins - 1,) pdf of F_n / <F_n>
    fn_histogram_bins: np.ndarray   # (bins,) edges [F_n / <F_n>]

    UNITS = {"contacts_bulk": "count", "contacts_boundary": "count", "coordination": "1",
             "mean_normal_force": "N/m", "strong_fraction": "1", "strong_force_share": "1",
             "fabric_anisotropy": "1", "fabric_angle": "deg",
             "fn_histogram": "1 (pdf of F_n/<F_n>)", "fn_histogram_bins": "F_n/<F_n>"}

    def plot(self, ax=None):
        """The pdf of F_n / <F_n> on a log scale with exp(-f) for reference; returns the
        axes (a new Figure's when ax is None)."""
        return force_distribution_axes(ax, self.fn_histogram_bins, self.fn_histogram)


class ForceNetwork:
    """Statistics of the contact network.

    strong: a contact is strong when F_n > strong <F_n> (the mean over disk-disk
    contacts; Radjai et al. 1998 use 1); bins: edges of the histogram of F_n / <F_n>."""

    def __init__(self, strong: float = 1.0, bins=None):
        self.strong = check_positive("force network: strong", strong)
        self.bins = np.linspace(0.0, 6.0, 61) if bins is None else np.asarray(bins)

    def compute(self, contacts: Contacts, n_particles: int) -> NetworkResult:
        """mean_normal_force [N/m] (disk-disk), strong_fraction (share of disk-disk
        contacts that are strong), strong_force_share (their share of sum F_n),
        coordination (2 C_disk-disk + C_wall) / N, fabric_anisotropy a = 2 (l1 - l2) of
        the fabric tensor sum n n / C over disk-disk contacts (0 isotropic), fabric_angle
        [deg] of its major axis from the horizontal, and the histogram of F_n / <F_n>."""
        c = loaded(contacts)
        bulk = np.asarray(c.j) >= 0
        fn = c.normal_force[bulk]
        n = c.normal[bulk]
        out = {"contacts_bulk": int(bulk.sum()), "contacts_boundary": int((~bulk).sum()),
               "coordination": (2 * int(bulk.sum()) + int((~bulk).sum())) / max(n_particles, 1),
               "fn_histogram_bins": self.bins}
        if not len(fn):
            return NetworkResult(**out, mean_normal_force=math.nan, strong_fraction=math.nan,
                                 strong_force_share=math.nan, fabric_anisotropy=math.nan,
                                 fabric_angle=math.nan,
                                 fn_histogram=np.zeros(len(self.bins) - 1))
        mean = float(fn.mean())
        strong = fn > strong_threshold(c, self.strong)
        anisotropy, angle = fabric(n)
        hist, _ = np.histogram(fn / mean, bins=self.bins, density=True)
        return NetworkResult(**out, mean_normal_force=mean,
                             strong_fraction=float(strong.mean()),
                             strong_force_share=float(fn[strong].sum() / fn.sum()),
                             fabric_anisotropy=anisotropy, fabric_angle=angle,
                             fn_histogram=hist)


@dataclass
class FrictionResult(Result):
    """Friction mobilisation of one frame's contacts (Friction.compute), or its means
    over frames (FrictionResult.mean). bulk: disk-disk, walls: the cell's walls."""

    sliding_fraction: float
    contacts: int
    mean_abs_mu_star_bulk: float
    sliding_fraction_bulk: float
    contacts_bulk: int
    mean_abs_mu_star_walls: float
    sliding_fraction_walls: float
    contacts_walls: int
    mean_abs_mu_star_intruder: float
    sliding_fraction_intruder: float
    contacts_intruder: int

    UNITS = {name: ("count" if name.startswith("contacts") else "1") for name in (
        "sliding_fraction", "contacts", "mean_abs_mu_star_bulk", "sliding_fraction_bulk",
        "contacts_bulk", "mean_abs_mu_star_walls", "sliding_fraction_walls",
        "contacts_walls", "mean_abs_mu_star_intruder", "sliding_fraction_intruder",
        "contacts_intruder")}


class Friction:
    """Friction mobilisation: a contact slides when |mu_star| >= sliding (default 0.99;
    mu_star = F_t / (mu F_n) is 1 on the Coulomb cone)."""

    def __init__(self, sliding: float = 0.99):
        if not 0 < sliding <= 1:
            raise IntrudemError(f"friction: sliding must be in (0, 1], got {sliding}")
        self.sliding = float(sliding)

    def compute(self, contacts: Contacts, wall_names) -> FrictionResult:
        """sliding_fraction over all loaded contacts, and per kind (bulk: disk-disk,
        walls: the cell's walls, intruder) the mean |mu_star|, the sliding fraction and
        the count."""
        c = loaded(contacts)
        mu = np.abs(c.mu_star)
        kind = kinds(c, wall_names)
        out = {"sliding_fraction": float(np.mean(mu >= self.sliding)) if len(mu) else math.nan,
               "contacts": int(len(mu))}
        for k, label in (("bulk", "bulk"), ("wall", "walls"), ("intruder", "intruder")):
            sel = kind == k
            out[f"mean_abs_mu_star_{label}"] = float(mu[sel].mean()) if sel.any() else math.nan
            out[f"sliding_fraction_{label}"] = (float(np.mean(mu[sel] >= self.sliding))
                                                if sel.any() else math.nan)
            out[f"contacts_{label}"] = int(sel.sum())
        return FrictionResult(**out)


# the FrictionResult quantities against H (FrictionHeightResult), with the figure's labels
FRICTION_AGAINST_H = {"mean_abs_mu_star_bulk": "mean |mu*|, bulk",
                      "mean_abs_mu_star_walls": "mean |mu*|, walls",
                      "sliding_fraction": "sliding fraction",
                      "sliding_fraction_bulk": "sliding fraction, bulk",
                      "sliding_fraction_walls": "sliding fraction, walls"}


@dataclass
class FrictionHeightResult(Result):
    """Friction mobilisation against the intruder's height H: per bin of H (B,) the mean
    over its frames (FrictionResult.mean) of mean_abs_mu_star_bulk, _walls [1] and the
    sliding fractions [1] (all, bulk, walls); frames (B,) in each bin; bin_edges (B+1,),
    bin_heights (B,) [m]. Marks [m] (NaN when not given): H_beta, the cone's wall height
    above the top face; cone_surface_height = surface - y_top - H_beta, the H above which
    the cone's sides would reach the free surface before the walls; top_layer, the H
    above which the drag force has no events. means: the per-bin FrictionResults."""

    mean_abs_mu_star_bulk: np.ndarray
    mean_abs_mu_star_walls: np.ndarray
    sliding_fraction: np.ndarray
    sliding_fraction_bulk: np.ndarray
    sliding_fraction_walls: np.ndarray
    frames: np.ndarray
    bin_edges: np.ndarray
    bin_heights: np.ndarray
    H_beta: float = math.nan
    cone_surface_height: float = math.nan
    top_layer: float = math.nan
    means: list = dataclasses.field(default_factory=list, repr=False)

    UNITS = {**{k: "1" for k in FRICTION_AGAINST_H}, "frames": "count", "bin_edges": "m",
             "bin_heights": "m", "H_beta": "m", "cone_surface_height": "m",
             "top_layer": "m"}
    HIDDEN = ("means",)

    def plot(self, ax=None):
        """Mean |mu*| (bulk, walls) and the sliding fraction against H [mm], with the
        cone's surface height and the top layer marked; returns the axes (a new
        Figure's when ax is None)."""
        return friction_height_axes(ax, self)


class FrictionByHeight:
    """Per-frame FrictionResults binned against H. bins: the number of equal bins of H
    over the frames' heights, or their edges [m] (increasing)."""

    def __init__(self, bins=10):
        self.bins = check_bins(bins, "friction by height")

    def compute(self, frictions: list, heights, *, H_beta: float | None = None,
                surface: float | None = None, y_top: float = 0.0,
                top_layer: float | None = None) -> FrictionHeightResult:
        """frictions (F,): Friction.compute of each frame; heights (F,) [m]: the
        intruder's height at each; H_beta [m]: the cone's height where its sides reach
        the walls, above the top face (needs surface [m], the free surface, and y_top
        [m], the top face above H, to be placed on the H axis); top_layer [m]: the
        intruder height above which the drag force has no events (DragResult's
        last_event_height)."""
        edges, index = height_bins(heights, self.bins, "friction by height")
        if len(frictions) != len(index):
            raise IntrudemError(f"friction by height: frictions must be one per frame "
                                f"({len(index)}), got {len(frictions)}")
        if H_beta is not None and surface is None:
            raise IntrudemError("friction by height: H_beta needs the free surface "
                                "(surface [m]) to be placed against H")
        means = [FrictionResult.mean([f for f, i in zip(frictions, index) if i == b])
                 for b in range(len(edges) - 1)]
        nan = math.nan
        h_beta = nan if H_beta is None else float(H_beta)
        return FrictionHeightResult(
            **{k: np.array([getattr(m, k) for m in means], dtype=float)
               for k in FRICTION_AGAINST_H},
            frames=np.bincount(index[index >= 0], minlength=len(edges) - 1),
            bin_edges=edges, bin_heights=0.5 * (edges[:-1] + edges[1:]), H_beta=h_beta,
            cone_surface_height=(float(surface) - y_top - h_beta if surface is not None
                                 else nan),
            top_layer=nan if top_layer is None else float(top_layer), means=means)
