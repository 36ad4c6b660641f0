"""Worn bearing surfaces: node sets with a depth field, and everything derived.

A :class:`WornSurface` owns the node directions, triangles, node areas and the
accumulated wear depth of one component.  Everything derived from the depth
(the latitude–longitude lookup grid of the hot loop, the worn vertex
positions, the coal BVH) is rebuilt by one call, :meth:`WornSurface.derived`,
keyed on a hash of the depth, so it can never go stale.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from hipdyn.cells import build_cells
from hipdyn.layout import SurfaceNodes
from hipdyn.mesh import cap, cup_areas, cup_axis, cup_with_rim, icosphere, node_areas
from hipdyn.wear.stripe_band import MOMENT_COUNT

if TYPE_CHECKING:
    from hipdyn.params import Case

#: latitude–longitude lookup resolution [deg]
LOOKUP_RESOLUTION_DEG = 0.5
#: least grid cells added on each side of a queried lookup window (else half its size),
#: so that a spreading worn region re-queries the nearest nodes rarely
LOOKUP_WINDOW_MARGIN = 12
#: the lookup's nearest-node search looks this many node spacings out (a point with its
#: nearest node beyond 2 reads no wear; one with fewer than 3 nodes inside is searched again)
LOOKUP_SEARCH_SPACINGS = 4.0


@dataclass
class WornSurface:
    """One bearing surface and its wear depth.

    Attributes
    ----------
    name : {"head", "cup"}
    frame : {"femur", "pelvis"}
    radius_m : float
        Unworn radius.
    directions : (n, 3) unit vectors in ``frame``.
    faces : (m, 3) int64 triangles.
    areas_m2 : (n,) node areas on the unworn surface.
    depth_m : (n,) accumulated wear depth (positive = material removed), along the
        node's direction.
    radii_m : (n,) or None
        The nodes' unworn distances from the centre when they differ from
        ``radius_m``: the cup's rim-edge nodes (:func:`cup_surface`) sit on the
        torus rounding the rim, at ``|p| > R_c``.  None: all at ``radius_m``.
    rim_depth_m : (n,)
        The part of ``depth_m`` worn while the head bore on the rim edge (the
        solved pressure's rim rows).  It counts in the wear (volumes, maps), but
        the contact reads ``contact_depth_m`` = depth less it: the rim's wear
        enters the contact as the edge's rounding instead
        (:func:`hipdyn.contact.rim.round_off`), because the nodes are coarser than
        the rim band and a node-scale groove fed back there wears unstably.
    severe_depth_m : (n,)
        The part of ``depth_m`` worn in the severe regime of a mild/severe law (its
        ``(r − 1) k Σ s p |v| Δt``): the surface damage of
        :meth:`hipdyn.wear.laws.Transition.damaged_severe_work` reads it.
    creep_depth_m : (n,)
        The liner's creep (permanent deformation) along the node's direction
        (:mod:`hipdyn.wear.creep`).  It moves the surface as wear does, so the contact
        reads it (``contact_depth_m``) and the penetration counts it, but it removes
        no material: the volumes, the linear wear and ``depth_m`` leave it out.
    stripe_moments : (6,)
        The rim rows' wear resolved on the band solver's cells: the volume-weighted moments
        of its positions in the projection of ``stripe_frame`` (:mod:`hipdyn.stripe`).
    stripe_frame : (3, 3) or None
        The frame of those moments (rows: centre direction and a tangent basis, in
        ``frame``), fixed at the volume-weighted mean direction of the surface's first cycle
        with rim rows; None before it.
    """

    name: str
    frame: str
    radius_m: float
    directions: np.ndarray
    faces: np.ndarray
    areas_m2: np.ndarray
    depth_m: np.ndarray = field(default=None)
    radii_m: np.ndarray | None = None
    rim_depth_m: np.ndarray = field(default=None)
    creep_depth_m: np.ndarray = field(default=None)
    severe_depth_m: np.ndarray = field(default=None)
    stripe_moments: np.ndarray = field(default=None)
    stripe_frame: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, repr=False)
    _cells: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.depth_m is None:
            self.depth_m = np.zeros(len(self.directions))
        if self.rim_depth_m is None:
            self.rim_depth_m = np.zeros(len(self.directions))
        if self.creep_depth_m is None:
            self.creep_depth_m = np.zeros(len(self.directions))
        if self.severe_depth_m is None:
            self.severe_depth_m = np.zeros(len(self.directions))
        if self.stripe_moments is None:
            self.stripe_moments = np.zeros(MOMENT_COUNT)

    # -- wear figures ------------------------------------------------------------------

    @property
    def volume_m3(self) -> float:
        """Volumetric wear ``Σ h dA`` [m³]."""
        return float(np.dot(self.depth_m, self.areas_m2))

    @property
    def linear_m(self) -> float:
        """Linear wear: the largest depth [m]."""
        return float(self.depth_m.max(initial=0.0))

    @property
    def node_radii_m(self) -> np.ndarray:
        """(n,) unworn distance of each node from the centre [m]."""
        if self.radii_m is None:
            return np.full(len(self.directions), float(self.radius_m))
        return self.radii_m

    def unworn_vertices_m(self) -> np.ndarray:
        """Unworn node positions in ``frame`` [m] (sphere and, for a cup, its rim edge)."""
        return self.directions * self.node_radii_m[:, None]

    def vertices_m(self) -> np.ndarray:
        """Worn (and crept) surface points in ``frame`` [m]: the head shrinks, the cup grows."""
        sign = -1.0 if self.name == "head" else 1.0
        moved = self.depth_m + self.creep_depth_m
        return self.directions * (self.node_radii_m + sign * moved)[:, None]

    @property
    def worn(self) -> bool:
        """Whether the surface has moved from its unworn shape (wear or creep)."""
        return bool(np.any(self.depth_m) or np.any(self.creep_depth_m))

    @property
    def contact_depth_m(self) -> np.ndarray:
        """(n,) the depth the contact reads: ``depth_m`` less the rim edge's wear, plus the
        creep."""
        depth = self.depth_m
        if np.any(self.rim_depth_m):
            depth = np.maximum(depth - self.rim_depth_m, 0.0)
        if np.any(self.creep_depth_m):
            depth = depth + self.creep_depth_m
        return depth

    @property
    def penetration_node(self) -> int:
        """Index of the node where wear and creep together go deepest."""
        return int(np.argmax(self.depth_m + self.creep_depth_m)) if len(self.depth_m) else 0

    @property
    def penetration_m(self) -> tuple[float, float]:
        """(wear, creep) [m] at :attr:`penetration_node`: the penetration into the surface is
        their sum, split exactly into its two parts."""
        if not len(self.depth_m):
            return 0.0, 0.0
        i = self.penetration_node
        return float(self.depth_m[i]), float(self.creep_depth_m[i])

    @property
    def rim_volume_m3(self) -> float:
        """The volume worn on the rim edge ``Σ h_rim dA`` [m³]."""
        return float(np.dot(self.rim_depth_m, self.areas_m2))

    def add_depth(self, increment_m: np.ndarray, rim_share=None, severe_share=None) -> None:
        """Add a depth increment (e.g. one cycle's wear times ΔN); ``rim_share`` (n,) is
        each node's fraction of it worn on the rim edge, ``severe_share`` (n,) its fraction
        worn in the severe regime (``severe_depth_m``, which surface damage reads)."""
        self.depth_m = self.depth_m + increment_m
        if rim_share is not None:
            self.rim_depth_m = self.rim_depth_m + increment_m * rim_share
        if severe_share is not None:
            self.severe_depth_m = self.severe_depth_m + increment_m * severe_share

    def add_stripe(self, moments: np.ndarray) -> None:
        """Add resolved stripe moments (one cycle's times ΔN; :mod:`hipdyn.stripe`)."""
        self.stripe_moments = self.stripe_moments + np.asarray(moments, dtype=float)

    def add_creep(self, increment_m: np.ndarray) -> None:
        """Add a creep depth increment [m] (moves the surface, removes no material)."""
        self.creep_depth_m = self.creep_depth_m + increment_m

    # -- derived data, one call -----------------------------------------------------------

    def _key(self) -> str:
        return hashlib.blake2b(self.depth_m.tobytes() + self.rim_depth_m.tobytes()
                               + self.creep_depth_m.tobytes(), digest_size=16).hexdigest()

    def derived(self) -> dict:
        """Lookup grid, worn vertices and coal model for the current depth.

        Returns
        -------
        dict with ``grid`` ((n_lat+1, n_lon+1) depth [m] for
        :func:`hipdyn.contact.lookup.depth_lookup`), ``vertices`` (n, 3) and ``bvh``
        (coal.BVHModelOBBRSS of the worn triangles, built on first use).
        """
        key = self._key()
        if self._cache.get("key") != key:
            self._cache = {"key": key, "grid": self._lookup_grid(), "vertices": self.vertices_m()}
        return self._cache

    def bvh(self):
        """coal BVH of the worn surface (refitted whenever the depth changed).

        The first call builds it; after a depth change the same model gets the worn
        vertices and its bounding volumes are refitted bottom-up (the triangles do not
        change): 0.08 s instead of a 0.14 s rebuild on the level-6 cup.  The model sits
        in a box ``[model, owner, key]``: ``key`` the depth state it holds.  A copy of
        the surface (which shares the box through its old cache) finds the key moved on
        when the original refits and builds its own; it never refits the original's.
        """
        d = self.derived()
        box = d.get("bvh")
        if box is None or box[2] != d["key"]:
            import coal

            verts = np.asarray(d["vertices"], dtype=float)
            box = getattr(self, "_bvh_box", None)
            if box is not None and box[1] == id(self) and box[0].num_vertices == len(verts):
                sv = coal.StdVec_Vec3s()
                sv.extend(list(verts))
                box[0].beginReplaceModel()
                box[0].replaceSubModel(sv)
                box[0].endReplaceModel(True, True)
                box[2] = d["key"]
            else:
                model = coal.BVHModelOBBRSS()
                model.beginModel(len(self.faces), len(verts))
                model.addVertices(verts)
                model.addTriangles(np.asarray(self.faces, dtype=np.int64))
                model.endModel()
                box = self._bvh_box = [model, id(self), d["key"]]
            d["bvh"] = box
        return box[0]

    def __getstate__(self):
        # pickled (a dask worker's surfaces) without the coal model, which is rebuilt on
        # first use: a worn level-5 surface pickled to 26 MB with it, 0.6 MB without
        state = dict(self.__dict__)
        state.pop("_bvh_box", None)
        cache = state.get("_cache")
        if isinstance(cache, dict) and "bvh" in cache:
            state["_cache"] = {k: v for k, v in cache.items() if k != "bvh"}
        return state

    def _lookup_grid(self) -> np.ndarray:
        n_lat = round(180.0 / LOOKUP_RESOLUTION_DEG)
        n_lon = 2 * n_lat
        grid = np.zeros((n_lat + 1, n_lon + 1))
        depth = self.contact_depth_m
        worn = depth > 0
        if not np.any(worn):
            return grid
        # Only the grid window around the worn nodes needs values; elsewhere h = 0.
        spacing = np.sqrt(np.mean(self.areas_m2)) / self.radius_m
        u = self.directions[worn]
        lat_n = np.arcsin(np.clip(u[:, 2], -1, 1))
        lon_n = np.arctan2(u[:, 1], u[:, 0])
        step = np.pi / n_lat
        pad = 3.0 * spacing
        i0 = max(int((lat_n.min() - pad + np.pi / 2) / step), 0)
        i1 = min(int((lat_n.max() + pad + np.pi / 2) / step) + 1, n_lat)
        if lon_n.max() - lon_n.min() < np.pi and np.cos(lat_n).min() > 0.05:
            pad_lon = pad / np.cos(np.abs(lat_n).max() + pad)
            j0 = max(int((lon_n.min() - pad_lon + np.pi) / step), 0)
            j1 = min(int((lon_n.max() + pad_lon + np.pi) / step) + 1, n_lon)
        else:
            j0, j1 = 0, n_lon
        idx, w, w_sum, far = self._lookup_weights(i0, i1, j0, j1, spacing)
        vals = np.sum(w * depth[idx], axis=-1) / w_sum
        vals[far] = 0.0
        grid[i0:i1 + 1, j0:j1 + 1] = vals
        return grid

    def _lookup_weights(self, i0: int, i1: int, j0: int, j1: int, spacing: float):
        """The 3 nearest nodes of each grid point of rows i0..i1, columns j0..j1, their
        inverse-distance weights and the weights' sum, and the points too far from any
        node.  (Not normalised here: the division after the weighted sum keeps the grid
        bit for bit as it was when the weights were computed on every call.)

        They depend on the node directions only, not on the depth, so one window is
        kept and sliced while the worn region stays inside it (a cup's wear spreads
        slowly, and the nearest-node query was most of this lookup's cost).  A window
        that outgrows it is queried with a margin, so growth re-queries rarely.
        """
        n_lat = round(180.0 / LOOKUP_RESOLUTION_DEG)
        c = self._cells.get("lookup")
        if c is None or not (c[0] <= i0 and i1 <= c[1] and c[2] <= j0 and j1 <= c[3]):
            # a margin of half the window each side: a growing region re-queries a
            # logarithmic number of times
            mi = max(LOOKUP_WINDOW_MARGIN, (i1 - i0) // 2)
            mj = max(LOOKUP_WINDOW_MARGIN, (j1 - j0) // 2)
            a0, a1 = max(i0 - mi, 0), min(i1 + mi, n_lat)
            b0, b1 = max(j0 - mj, 0), min(j1 + mj, 2 * n_lat)
            step = np.pi / n_lat
            la, lo = np.meshgrid(-np.pi / 2 + step * np.arange(a0, a1 + 1),
                                 -np.pi + step * np.arange(b0, b1 + 1), indexing="ij")
            pts = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)],
                           axis=-1)
            if "kdtree" not in self._cells:
                self._cells["kdtree"] = cKDTree(self.directions)
            tree, flat = self._cells["kdtree"], pts.reshape(-1, 3)
            # inverse-distance weights of the 3 nearest nodes: smooth and local.  The search
            # is bounded: an unbounded one from a point far from every node (beyond a cup's
            # rim, half of a polyethylene cup's window) searches most of the tree, 2.2 s of
            # a 1-Mc mop-uhmwpe run's 37.  A point whose 3 nearest lie within the bound gets
            # the unbounded answer; one near a node but without 3 within it is asked again
            dist, idx = tree.query(flat, k=3,
                                   distance_upper_bound=LOOKUP_SEARCH_SPACINGS * spacing)
            # beyond a cup's rim the nearest node is far away: no wear there (those points
            # read node 0 with unit weights, and are zeroed after the sum)
            far = ~(dist[:, 0] <= 2.0 * spacing)
            again = ~far & ~np.isfinite(dist[:, 2])
            if again.any():
                dist[again], idx[again] = tree.query(flat[again], k=3)
            dist[far], idx[far] = 1.0, 0
            w = 1.0 / np.maximum(dist, 1e-9) ** 2
            w_sum = np.sum(w, axis=1)
            shape = la.shape
            c = (a0, a1, b0, b1, idx.reshape(*shape, 3), w.reshape(*shape, 3),
                 w_sum.reshape(shape), far.reshape(shape))
            self._cells["lookup"] = c
        a0, _, b0, _, idx, w, w_sum, far = c
        rows = slice(i0 - a0, i1 - a0 + 1)
        cols = slice(j0 - b0, j1 - b0 + 1)
        return idx[rows, cols], w[rows, cols], w_sum[rows, cols], far[rows, cols]

    def kernel_nodes(self, cell_level: int) -> SurfaceNodes:
        """This surface's nodes for the wear kernel, with a zeroed depth increment.

        The cells depend on the node directions only, never on the depth, so
        they are built once per surface.
        """
        key = ("cells", cell_level)
        if key not in self._cells:
            centres, _ = icosphere(cell_level)
            self._cells[key] = (centres, *build_cells(self.directions, centres))
        n = len(self.directions)
        return SurfaceNodes(np.ascontiguousarray(self.directions), np.zeros(n),
                            np.ascontiguousarray(self.areas_m2), *self._cells[key],
                            np.zeros(n, dtype=np.int64))


def head_surface(radius_m: float, level: int) -> WornSurface:
    """Full sphere of the head in the femur frame."""
    v, f = icosphere(level)
    return WornSurface("head", "femur", radius_m, v, f, node_areas(v, f, radius_m))


def cup_surface(radius_m: float, axis: np.ndarray, half_angle_deg: float,
                level: int, edge_radius_m: float | None = None) -> WornSurface:
    """The cup in the pelvis frame: its spherical bearing cap and, given ``edge_radius_m``,
    the rounded rim edge (:func:`hipdyn.mesh.cup_with_rim`), so rim wear has nodes.

    Without ``edge_radius_m`` the cap alone (icosphere faces within θ_b).
    """
    if edge_radius_m is None:
        v, f, _ = cap(level, axis, half_angle_deg)
        fraction = (1.0 - np.cos(np.deg2rad(half_angle_deg))) / 2.0
        return WornSurface("cup", "pelvis", radius_m, v, f,
                           node_areas(v, f, radius_m, fraction))
    dirs, radii, faces, on_edge = cup_with_rim(level, axis, half_angle_deg, radius_m,
                                               edge_radius_m)
    areas = cup_areas(dirs * radii[:, None], faces, on_edge, radius_m,
                      float(np.deg2rad(half_angle_deg)), edge_radius_m)
    return WornSurface("cup", "pelvis", radius_m, dirs, faces, areas, radii_m=radii)


def surfaces_for(case: Case) -> tuple[WornSurface, WornSurface]:
    """Unworn head (femur frame) and cup (pelvis frame, bearing cap and rim edge) of a case."""
    g = case.geometry
    head = head_surface(g.head_radius_m, case.wear.mesh_level)
    axis = cup_axis(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
    cup = cup_surface(g.cup_radius_m, axis, g.cup_half_angle_deg, case.wear.mesh_level,
                      g.rim_edge_radius_m)
    return head, cup
