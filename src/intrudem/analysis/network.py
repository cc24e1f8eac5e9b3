"""Percolation and isotropy of the force network: whether the strong network
still joins the intruder to the side walls, and the fabric of the contacts in regions
around the intruder (above it, and between it and each wall).

The paper's observation: in the top layer the network above the intruder becomes
isotropic and no longer percolates from the intruder to the walls. `Percolation` tests
the second per frame, `RegionalFabric` the first; `intruder_regions` gives the regions.
Contact tables follow `Contacts` (j >= 0 a disk, j = -1 - w sphero-line w of
`wall_names`; normal unit from j to i; F_n [N/m]); only loaded contacts (F_n > 0) count.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import IntrudemError, check_positive, check_range
from ..engine.state import Contacts, body_of
from .contacts import fabric, loaded, segments, strong_threshold
from .result import Result
from ..plots.report import series_axes

CHAINS = ("chain_contacts", "chain_contacts_left", "chain_contacts_right")


@dataclass
class PercolationResult(Result):
    """Whether the strong network of one frame joins the intruder to the side walls
    (Percolation.compute); in a mean over frames (PercolationResult.mean) each boolean is
    the fraction of frames where it holds, and the chains are means over the frames that
    have one.

    percolates: a chain to either wall; percolates_left / _right: to walls[0] / walls[1];
    chain_contacts: contacts (hops) of the shortest chain to either wall, -1 without;
    chain_length [m]: its length, the sum of its branches (centre to centre, centre to
    contact point at the intruder and the wall), NaN without; the same per side;
    strong_threshold [N/m]: the F_n above which a contact is in the network;
    strong_contacts: the loaded contacts above it; intruder_cluster: the disks joined to
    the intruder through them (walls not crossed)."""

    percolates: bool
    percolates_left: bool
    percolates_right: bool
    chain_contacts: int
    chain_length: float
    chain_contacts_left: int
    chain_length_left: float
    chain_contacts_right: int
    chain_length_right: float
    strong_threshold: float
    strong_contacts: int
    intruder_cluster: int

    UNITS = {"percolates": "1 (bool; fraction of frames in a mean)",
             "percolates_left": "1 (bool; fraction of frames in a mean)",
             "percolates_right": "1 (bool; fraction of frames in a mean)",
             "chain_contacts": "count", "chain_length": "m",
             "chain_contacts_left": "count", "chain_length_left": "m",
             "chain_contacts_right": "count", "chain_length_right": "m",
             "strong_threshold": "N/m", "strong_contacts": "count",
             "intruder_cluster": "count"}

    @classmethod
    def mean(cls, results: list):
        """Field-wise mean over frames: the booleans become the fraction of frames with a
        percolating chain; a frame without a chain (chain_contacts -1, length NaN) is left
        out of the chains' means."""
        return super().mean([dataclasses.replace(r, **{k: (math.nan if getattr(r, k) < 0
                                                           else getattr(r, k))
                                                       for k in CHAINS})
                             for r in results])

    @classmethod
    def fraction(cls, results: list) -> float:
        """The fraction of frames whose strong network joins the intruder to a wall (NaN
        for no frames)."""
        return float(cls.mean(results).percolates)


class Percolation:
    """Does the strong force network join the intruder to the side walls?

    strong: a loaded contact is in the network when F_n > strong <F_n>, <F_n> the mean
    over the loaded disk-disk contacts (1: the strong network of Radjai et al. 1998, as in
    ForceNetwork; 0: every loaded contact); walls: the names of the left and right side
    walls in the contact table's wall_names; intruder: the intruder's name there.

    The graph's nodes are the disks and one node per sphero-line; its edges the network's
    contacts. Sphero-lines end a chain and never link one: a chain through the bottom
    would join both walls through the corner disks. The shortest chain is the one of
    fewest contacts, and of those the one of least length."""

    def __init__(self, strong: float = 1.0, walls=("left", "right"),
                 intruder: str = "intruder"):
        self.strong = check_range("percolation: strong", strong, unit="(times <F_n>)")
        names = tuple(walls) if isinstance(walls, (list, tuple)) else ()
        if (len(names) != 2 or not all(isinstance(w, str) and w for w in names)
                or names[0] == names[1]):
            raise IntrudemError(f"percolation: walls must be two different sphero-line "
                                f"names (left, right), got {walls!r}")
        if not isinstance(intruder, str) or not intruder or intruder in names:
            raise IntrudemError(f"percolation: intruder must be a sphero-line name other "
                                f"than the walls {names}, got {intruder!r}")
        self.walls, self.intruder = names, intruder

    def compute(self, contacts: Contacts, position: np.ndarray) -> PercolationResult:
        """The chains of one frame: contacts, its contact table (wall_names must name the
        walls and the intruder); position (N, 2) [m] of the disks' centres."""
        position = np.asarray(position, dtype=float)
        # a body of several lines (intruder:0, intruder:1, ...) is one node: its first line's
        names = [body_of(w) for w in contacts.wall_names]
        node = np.array([names.index(w) for w in names], dtype=int)
        missing = [w for w in (*self.walls, self.intruder) if w not in names]
        if missing:
            raise IntrudemError(f"percolation: no sphero-line called {missing[0]!r} in the "
                                f"contact table (wall_names: {names}); pass walls=/intruder=")
        c = loaded(contacts)
        n = _check_table(c, position, len(names), "percolation")
        segs, fn = segments(c, position)
        branch = np.hypot(*(segs[:, 1] - segs[:, 0]).T)
        threshold = strong_threshold(c, self.strong)
        strong = fn > threshold
        a = c.i.astype(int)[strong]
        j = c.j.astype(int)[strong]
        b = np.where(j >= 0, j, n + node[np.maximum(-1 - j, 0)])  # line w: n + its body
        branch = branch[strong]
        source = n + names.index(self.intruder)
        disk = j >= 0
        out = {"strong_threshold": threshold, "strong_contacts": int(strong.sum()),
               "intruder_cluster": _cluster(a, b, disk | (b == source), n + len(names),
                                            source)}
        for side, wall in zip(("left", "right"), self.walls):
            target = n + names.index(wall)
            hops, length = _chain(a, b, branch, disk | (b == source) | (b == target),
                                  n + len(names), source, target)
            out[f"percolates_{side}"] = hops > 0
            out[f"chain_contacts_{side}"], out[f"chain_length_{side}"] = hops, length
        best = min(("left", "right"), key=lambda s: (out[f"chain_contacts_{s}"] < 0,
                                                      out[f"chain_contacts_{s}"],
                                                      out[f"chain_length_{s}"]))
        return PercolationResult(percolates=out["percolates_left"] or out["percolates_right"],
                                 chain_contacts=out[f"chain_contacts_{best}"],
                                 chain_length=out[f"chain_length_{best}"], **out)


def _check_table(c: Contacts, position: np.ndarray, walls: int | None, what: str) -> int:
    """The number of disks N; IntrudemError when position is not (N, 2) or a row names a
    disk (or, unless walls is None, a sphero-line) that does not exist."""
    if position.ndim != 2 or position.shape[1] != 2:
        raise IntrudemError(f"{what}: position must be (N, 2) [m], got shape {position.shape}")
    n = len(position)
    i, j = np.asarray(c.i).astype(int), np.asarray(c.j).astype(int)
    if len(i) and (i.min() < 0 or i.max() >= n or j.max() >= n
                   or walls is not None and (-1 - j).max() >= walls):
        raise IntrudemError(f"{what}: the contact table names disks or sphero-lines beyond "
                            f"the {n} positions"
                            + (f" and {walls} wall_names" if walls is not None else "")
                            + " given")
    return n


def _edge_key(a, b, nodes):
    """One integer per unordered pair of nodes."""
    return np.minimum(a, b).astype(np.int64) * nodes + np.maximum(a, b)


def _graph(a, b, weight, nodes):
    """Undirected sparse graph of edges a-b (one per pair: the lightest of duplicates),
    with the sorted keys of its pairs (_edge_key) and the index of each pair's edge."""
    from scipy.sparse import coo_matrix

    key = _edge_key(a, b, nodes)
    order = np.lexsort((weight, key))
    keys, first = np.unique(key[order], return_index=True)
    keep = order[first]
    lo, hi = np.minimum(a, b)[keep], np.maximum(a, b)[keep]
    return coo_matrix((weight[keep], (lo, hi)), shape=(nodes, nodes)).tocsr(), keys, keep


def _cluster(a, b, keep, nodes, source) -> int:
    """The disks in the source's connected component of the edges kept."""
    from scipy.sparse.csgraph import connected_components

    if not keep.any():
        return 0
    graph, _, _ = _graph(a[keep], b[keep], np.ones(int(keep.sum())), nodes)
    _, label = connected_components(graph, directed=False)
    return int((label == label[source]).sum()) - 1


def _chain(a, b, branch, keep, nodes, source, target) -> tuple[int, float]:
    """Contacts and length [m] of the chain of fewest contacts (then least length) from
    source to target over the edges kept; (-1, NaN) without one."""
    from scipy.sparse.csgraph import shortest_path

    if not keep.any():
        return -1, math.nan
    a, b, branch = a[keep], b[keep], branch[keep]
    # weight 1 + eps l with eps sum(l) < 1: fewer contacts always wins, length breaks ties;
    # every weight >= 1, so no edge is mistaken for a missing (zero) entry
    total = float(branch.sum())
    eps = 0.5 / total if total > 0 else 0.0
    graph, keys, edge = _graph(a, b, 1.0 + eps * branch, nodes)
    dist, pred = shortest_path(graph, method="D", directed=False, indices=source,
                               return_predecessors=True)
    if not np.isfinite(dist[target]):
        return -1, math.nan
    path, node = [target], target
    while node != source:
        node = int(pred[node])
        path.append(node)
    path = np.array(path)
    links = edge[np.searchsorted(keys, _edge_key(path[:-1], path[1:], nodes))]
    return len(path) - 1, float(branch[links].sum())


@dataclass
class RegionFabric(Result):
    """The contact fabric of one region (disk-disk contacts whose contact point, or both
    centres, lie inside): anisotropy a = 2 (l1 - l2) of sum n n / C (0 isotropic, 2 all
    along one axis) and its major axis [deg] from the horizontal in [0, 180); the same of
    the force-weighted tensor sum F_n n n / sum F_n; contacts: their count. NaN below
    `min_contacts`. In a mean over frames the angles are axial means (of 2 theta)."""

    anisotropy: float
    angle: float
    force_anisotropy: float
    force_angle: float
    contacts: int

    UNITS = {"anisotropy": "1", "angle": "deg", "force_anisotropy": "1",
             "force_angle": "deg", "contacts": "count"}

    @classmethod
    def mean(cls, results: list):
        """Field-wise mean over frames; the angles as axial means: half the angle of the
        mean of (cos 2 theta, sin 2 theta), NaN when that mean vanishes."""
        out = super().mean(results)
        for k in ("angle", "force_angle"):
            theta = np.radians([getattr(r, k) for r in results])
            theta = theta[np.isfinite(theta)]
            cs, sn = np.cos(2 * theta).sum(), np.sin(2 * theta).sum()
            setattr(out, k, (math.degrees(0.5 * math.atan2(sn, cs)) % 180.0
                             if len(theta) and math.hypot(cs, sn) > 1e-12 * len(theta)
                             else math.nan))
        return out


@dataclass
class FabricResult(Result):
    """The fabric of each region of one frame (RegionalFabric.compute), or their means
    over frames (FabricResult.mean): regions maps a region's name to its RegionFabric.
    to_dict() gives {name: {anisotropy, ...}}; UNITS are those of each region's keys."""

    regions: dict

    UNITS = RegionFabric.UNITS

    def __getitem__(self, name: str) -> RegionFabric:
        return self.regions[name]

    def to_dict(self) -> dict:
        return {name: r.to_dict() for name, r in self.regions.items()}

    @classmethod
    def mean(cls, results: list):
        """Each region's mean over the frames (the regions of the first frame)."""
        names = list(results[0].regions) if results else []
        return cls({k: RegionFabric.mean([r.regions[k] for r in results]) for k in names})


class RegionalFabric:
    """The fabric of the disk-disk contacts in rectangular regions.

    by: 'point' (default), a contact is in a region when its contact point is, or
    'centres', when both disks' centres are; regions are half-open, x0 <= x < x1 and
    y0 <= y < y1 [m], so that adjacent regions share no contact; min_contacts: fewer
    contacts in a region give NaN (default 1). A of C independent random normals is
    about sqrt(pi / C), not 0: compare regions with similar counts, or average frames."""

    def __init__(self, by: str = "point", min_contacts: int = 1):
        if by not in ("point", "centres"):
            raise IntrudemError(f"regional fabric: by must be 'point' or 'centres', "
                                f"got {by!r}")
        if (isinstance(min_contacts, bool) or not isinstance(min_contacts, (int, np.integer))
                or min_contacts < 1):
            raise IntrudemError(f"regional fabric: min_contacts must be an integer >= 1, "
                                f"got {min_contacts!r}")
        self.by, self.min_contacts = by, int(min_contacts)

    def compute(self, contacts: Contacts, position: np.ndarray, regions: dict) -> FabricResult:
        """The fabric per region: contacts, one frame's table; position (N, 2) [m] of the
        disks' centres; regions {name: (x0, x1, y0, y1)} [m] (intruder_regions)."""
        boxes = _check_regions(regions)
        position = np.asarray(position, dtype=float)
        c = loaded(contacts)
        _check_table(c, position, None, "regional fabric")
        bulk = np.asarray(c.j) >= 0
        n, fn = np.asarray(c.normal)[bulk], np.asarray(c.normal_force)[bulk]
        if self.by == "point":
            where = [np.asarray(c.point)[bulk]]
        else:
            where = [position[c.i.astype(int)[bulk]], position[c.j.astype(int)[bulk]]]
        out = {}
        for name, (x0, x1, y0, y1) in boxes.items():
            inside = np.logical_and.reduce([(p[:, 0] >= x0) & (p[:, 0] < x1) & (p[:, 1] >= y0)
                                            & (p[:, 1] < y1) for p in where])
            count = int(inside.sum())
            if count < self.min_contacts:
                out[name] = RegionFabric(math.nan, math.nan, math.nan, math.nan, count)
                continue
            a, angle = fabric(n[inside])
            fa, fangle = fabric(n[inside], fn[inside])
            out[name] = RegionFabric(a, angle, fa, fangle, count)
        return FabricResult(out)


def _check_regions(regions) -> dict:
    if not isinstance(regions, dict) or not regions:
        raise IntrudemError(f"regional fabric: regions must be a non-empty dict "
                            f"{{name: (x0, x1, y0, y1)}} [m], got {regions!r}")
    out = {}
    for name, box in regions.items():
        try:
            x0, x1, y0, y1 = (float(v) for v in box)
        except (TypeError, ValueError):
            raise IntrudemError(f"regional fabric: region {name!r} must be (x0, x1, y0, y1) "
                                f"[m], got {box!r}") from None
        if not all(map(math.isfinite, (x0, x1, y0, y1))) or x1 < x0 or y1 < y0:
            raise IntrudemError(f"regional fabric: region {name!r} needs finite "
                                f"x0 <= x1 and y0 <= y1 [m], got {box!r}")
        out[name] = (x0, x1, y0, y1)
    return out


def intruder_regions(x_intruder: float, y_intruder: float, length: float, thickness: float,
                     cell, free_surface: float, d_mean: float, *, widen: float = 1.0,
                     band: float = 2.0) -> dict:
    """The regions of the paper around an intruder centred at (x_intruder, y_intruder)
    [m], of total length and thickness [m], in a cell (x_left, x_right) [m] with the free
    surface at free_surface [m]; d_mean [m] the mean diameter. Returns {name: (x0, x1,
    y0, y1)} [m]:

    'top': above the intruder's top face up to the free surface (empty once the face
    reaches it), over its length widened by `widen` lengths on each side (default 1: three
    lengths, centred), clipped to the cell; 'left' / 'right': from each wall to the
    intruder's tip, over its thickness widened by `band` diameters above and below
    (default 2)."""
    x_c, y_c = float(x_intruder), float(y_intruder)
    length = check_positive("intruder regions: length", length, "m")
    thickness = check_positive("intruder regions: thickness", thickness, "m")
    d = check_positive("intruder regions: d_mean", d_mean, "m")
    widen = check_range("intruder regions: widen", widen, unit="(lengths)")
    band = check_range("intruder regions: band", band, unit="(diameters)")
    x_left, x_right = (float(v) for v in cell)
    if not (x_left <= x_c - 0.5 * length and x_c + 0.5 * length <= x_right):
        raise IntrudemError(f"intruder regions: the intruder ({x_c - 0.5 * length:g} to "
                            f"{x_c + 0.5 * length:g} m) must lie inside the cell {cell!r} m")
    top = y_c + 0.5 * thickness
    y0, y1 = y_c - 0.5 * thickness - band * d, top + band * d
    half = (0.5 + widen) * length
    return {"top": (max(x_left, x_c - half), min(x_right, x_c + half), top,
                    max(top, float(free_surface))),
            "left": (x_left, x_c - 0.5 * length, y0, y1),
            "right": (x_c + 0.5 * length, x_right, y0, y1)}


def plot_percolation(heights, results: list, ax=None):
    """The contacts of the shortest strong chain to each wall against H [mm] (heights
    (n,) [m], one PercolationResult per frame; gaps where a side does not percolate), the
    fraction of percolating frames in the title. Returns the axes (a new Figure's when ax
    is None)."""
    curves = [(f"to the {side} wall", np.array([r.chain_contacts_left if side == "left"
                                                else r.chain_contacts_right for r in results],
                                               dtype=float))
              for side in ("left", "right")]
    for _, v in curves:
        v[v < 0] = np.nan
    ax = series_axes(ax, heights, curves, "contacts in the shortest strong chain")
    share = PercolationResult.fraction(results)
    ax.set_title(f"intruder to a wall: {share:.2f} of the frames")
    return ax


def plot_fabric(heights, results: list, ax=None, force: bool = False):
    """The anisotropy of each region against H [mm] (heights (n,) [m], one FabricResult
    per frame; force: the force-weighted one). Returns the axes (a new Figure's when ax
    is None)."""
    key = "force_anisotropy" if force else "anisotropy"
    names = list(results[0].regions) if results else []
    curves = [(name, np.array([getattr(r[name], key) for r in results], dtype=float))
              for name in names]
    return series_axes(ax, heights, curves,
                       "anisotropy a = 2 (l1 - l2)" + (" (F_n weighted)" if force else ""))
