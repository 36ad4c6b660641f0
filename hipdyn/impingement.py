"""Neck–rim impingement over a gait cycle, with coal.

The femoral neck is read from the URDF (``urdf/hip.urdf``): the femur link's
``<visual name="neck">`` cylinders, in the femur frame (if the URDF names no
neck, every cylinder of the femur link is used).  The cup rim is the annular
face of the cup's opening: in the plane perpendicular to the pole axis at
``R_cup cos θ_b`` from the centre (θ_b = ``geometry.cup_half_angle_deg``, the
bearing arc is 2θ_b), from the bearing edge at radius ``R_cup sin θ_b``
outwards by ``rim_width_m``, as a coal triangle mesh.  The pole axis comes
from :func:`hipdyn.orientation.geometry_pole_axis`, so the cup angles are read
in the case's convention.

At each sampled instant the femur is placed by the gait's rotation about the
cup centre (the head centre's micrometre offsets are irrelevant at this scale)
and coal decides whether the neck cylinder and the rim mesh intersect.  The
**angular clearance** is the smallest further rotation of the femur about the
head centre that makes them touch: the femur is turned towards the rim point
angularly nearest the neck axis, and the contact angle is bracketed and
bisected with coal collision queries (negative: the rotation needed to get out
of an impinging position).  For a neck axis through the head centre and a
hemispherical cup this equals the closed form
``θ_b' − ∠(neck axis, opening axis) − asin(r_neck / R_cup)`` with
``θ_b' = 180° − θ_b`` (tests check it).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from hipdyn.errors import CaseError, ModelError
from hipdyn.orientation import describe, geometry_pole_axis

#: segments of the rim mesh around the circumference (0.13 µm chord sag at 14 mm)
RIM_SEGMENTS = 720
#: width of the rim face [m] (liner and shell wall)
RIM_WIDTH_M = 0.004
#: evaluation points per cycle
SAMPLES = 400
#: resolution of the clearance angle [deg]
TOLERANCE_DEG = 0.01
#: half-width of the bisection's first bracket about the previous instant's clearance [deg]
WARM_BRACKET_DEG = 0.05


@dataclass(frozen=True)
class NeckCylinder:
    """A cylinder of the femoral neck in the femur frame.

    Attributes
    ----------
    radius_m, length_m : float
    rotation : numpy.ndarray, shape (3, 3)
        Orientation of the cylinder frame (its axis is the local z) in the femur frame.
    centre_m : numpy.ndarray, shape (3,)
        Cylinder centre in the femur frame [m].
    """

    radius_m: float
    length_m: float
    rotation: np.ndarray
    centre_m: np.ndarray

    @property
    def axis(self) -> np.ndarray:
        """Unit axis pointing away from the head centre, femur frame."""
        a = self.rotation[:, 2]
        return a if a @ self.centre_m >= 0 else -a


def _floats(text: str | None, n: int, where: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or " ".join(["0"] * n)).split()])
    except ValueError:
        raise ModelError(f"{where}: expected {n} numbers, got {text!r}") from None
    if values.shape != (n,):
        raise ModelError(f"{where}: expected {n} numbers, got {text!r}")
    return values


def urdf_neck(urdf: str | Path | None = None) -> list[NeckCylinder]:
    """The neck cylinders of the URDF's femur link.

    Parameters
    ----------
    urdf : path, optional
        Default :data:`hipdyn.model.DEFAULT_URDF`.

    Raises
    ------
    ModelError
        Unreadable URDF, no femur link, or no cylinder on it.
    """
    from hipdyn.model import DEFAULT_URDF

    path = Path(urdf) if urdf else DEFAULT_URDF
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"{path}: cannot read the URDF ({exc})") from None
    femur = next((ln for ln in root.iter("link") if ln.get("name") == "femur"), None)
    if femur is None:
        raise ModelError(f"{path}: no link named 'femur'")
    visuals = femur.findall("visual")
    named = [v for v in visuals if v.get("name") == "neck"]
    out = []
    for vis in named or visuals:
        cyl = vis.find("geometry/cylinder")
        if cyl is None:
            continue
        origin = vis.find("origin")
        where = f"{path}: femur visual {vis.get('name') or '(unnamed)'}"
        xyz = _floats(None if origin is None else origin.get("xyz"), 3, where + " origin xyz")
        rpy = _floats(None if origin is None else origin.get("rpy"), 3, where + " origin rpy")
        # URDF rpy: fixed-axis roll about x, pitch about y, yaw about z (R = Rz Ry Rx)
        rot = Rotation.from_euler("xyz", rpy).as_matrix()
        out.append(NeckCylinder(float(cyl.get("radius")), float(cyl.get("length")), rot, xyz))
    if not out:
        raise ModelError(f"{path}: the femur link has no cylinder to check against the cup "
                         "rim; add a <visual name=\"neck\"> cylinder")
    return out


def rim_mesh(geometry, width_m: float = RIM_WIDTH_M,
             segments: int = RIM_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (2N, 3) [m] and triangles (2N, 3) of the rim face, pelvis frame."""
    if not width_m > 0:
        raise CaseError(f"rim width = {width_m}: must be > 0 m")
    pole = geometry_pole_axis(geometry)
    # an orthonormal frame (e1, e2, pole)
    helper = np.array([1.0, 0.0, 0.0]) if abs(pole[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(pole, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(pole, e1)
    half = math.radians(geometry.cup_half_angle_deg)
    radius = geometry.cup_radius_m
    height, inner = radius * math.cos(half), radius * math.sin(half)
    phi = np.arange(segments) * (2.0 * math.pi / segments)
    ring = np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2)
    vertices = np.vstack([height * pole + inner * ring,
                          height * pole + (inner + width_m) * ring])
    i = np.arange(segments)
    j = (i + 1) % segments
    faces = np.vstack([np.column_stack([i, j, segments + i]),
                       np.column_stack([j, segments + j, segments + i])])
    return vertices, faces


@dataclass
class ImpingementResult:
    """Neck–rim clearance over the sampled cycle.

    Attributes
    ----------
    time_s : numpy.ndarray, shape (n,)
    clearance_deg : numpy.ndarray, shape (n,)
        Angular clearance (negative while impinging).
    impinging : numpy.ndarray of bool, shape (n,)
        coal finds neck and rim intersecting.
    period_s : float
    cup_text : str
        The cup orientation and bearing arc, for messages.
    min_distance_mm : float
        coal's neck–rim distance at the instant of least clearance (0 if impinging).
    """

    time_s: np.ndarray
    clearance_deg: np.ndarray
    impinging: np.ndarray
    period_s: float
    cup_text: str
    min_distance_mm: float = float("nan")
    neck: list = field(default_factory=list, repr=False)

    @property
    def min_clearance_deg(self) -> float:
        return float(np.min(self.clearance_deg))

    @property
    def time_fraction(self) -> float:
        return float(np.mean(self.impinging))

    @property
    def phase_of_min(self) -> float:
        """Phase [% of the cycle] of the least clearance."""
        k = int(np.argmin(self.clearance_deg))
        return 100.0 * float(self.time_s[k]) / self.period_s

    def summary(self) -> dict[str, float]:
        """``min_neck_rim_clearance_deg`` and ``impingement_time_fraction``."""
        return {"min_neck_rim_clearance_deg": self.min_clearance_deg,
                "impingement_time_fraction": self.time_fraction}

    def warning(self) -> str | None:
        """A warning text when the range of motion impinges, else None."""
        if not self.impinging.any():
            return None
        return (f"neck-rim impingement over {100 * self.time_fraction:.1f} % of the cycle "
                f"(deepest {-self.min_clearance_deg:.1f}° past contact at "
                f"{self.phase_of_min:.1f} % of the cycle; {self.cup_text}): the gait's range of "
                "motion exceeds what the cup allows, the neck would lever the head out of the "
                "cup; the contact and wear results ignore it")

    def lines(self) -> list[str]:
        """What ``hipdyn gait show`` prints."""
        verdict = ("no impingement" if not self.impinging.any() else
                   f"IMPINGES over {100 * self.time_fraction:.1f} % of the cycle")
        return [f"neck-rim       min clearance {self.min_clearance_deg:.1f}° at "
                f"{self.phase_of_min:.1f} % of the cycle: {verdict}",
                f"  cup          {self.cup_text}"]


class _Scene:
    """coal objects of one neck cylinder and the rim, and the collision query."""

    def __init__(self, neck: NeckCylinder, vertices: np.ndarray, faces: np.ndarray):
        import coal

        self.coal = coal
        self.neck = neck
        self.shape = coal.Cylinder(float(neck.radius_m), float(neck.length_m))
        rim = coal.BVHModelOBBRSS()
        rim.beginModel(len(faces), len(vertices))
        rim.addVertices(np.ascontiguousarray(vertices, dtype=float))
        rim.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
        rim.endModel()
        self.rim = rim
        self.identity = coal.Transform3s()
        self.request = coal.CollisionRequest()
        self.result = coal.CollisionResult()
        self.rim_dirs = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)

    def _transform(self, femur_rotation: np.ndarray):
        rot = femur_rotation @ self.neck.rotation
        return self.coal.Transform3s(rot, femur_rotation @ self.neck.centre_m)

    def collides(self, femur_rotation: np.ndarray) -> bool:
        self.result.clear()
        return self.coal.collide(self.shape, self._transform(femur_rotation), self.rim,
                                 self.identity, self.request, self.result) > 0

    def distance_m(self, femur_rotation: np.ndarray) -> float:
        req, res = self.coal.DistanceRequest(), self.coal.DistanceResult()
        self.coal.distance(self.shape, self._transform(femur_rotation), self.rim,
                           self.identity, req, res)
        return max(float(res.min_distance), 0.0)

    def clearance_deg(self, femur_rotation: np.ndarray, guess: float | None = None
                      ) -> tuple[float, bool]:
        """Angular clearance [deg] (bisection on coal collisions) and the contact flag.

        ``guess`` (the clearance of the previous instant of a smooth motion) starts the
        bisection from a bracket of :data:`WARM_BRACKET_DEG` about it, widened until it
        holds the contact angle: the same answer to :data:`TOLERANCE_DEG`, in about half
        the collision queries of the search from the rim target.
        """
        axis = femur_rotation @ self.neck.axis
        k = int(np.argmax(self.rim_dirs @ axis))
        target = self.rim_dirs[k]
        turn = np.cross(axis, target)
        if np.linalg.norm(turn) < 1e-12:            # neck axis points at the rim
            turn = np.cross(axis, [1.0, 0.0, 0.0])
        turn /= np.linalg.norm(turn)
        to_target = math.degrees(math.acos(float(np.clip(axis @ target, -1.0, 1.0))))

        # Rodrigues' rotation by angle about the unit ``turn`` (scipy's Rotation costs
        # more than the formula for a single matrix)
        cross = np.array([[0.0, -turn[2], turn[1]], [turn[2], 0.0, -turn[0]],
                          [-turn[1], turn[0], 0.0]])
        outer = cross @ cross

        def hits(angle_deg: float) -> bool:
            a = math.radians(angle_deg)
            step = np.eye(3) + math.sin(a) * cross + (1.0 - math.cos(a)) * outer
            return self.collides(step @ femur_rotation)

        if guess is not None and math.isfinite(guess) and -90.0 < guess < to_target:
            warm = self._warm_bracket(hits, guess, to_target)
            if warm is not None:
                lo, hi = _bisect(hits, *warm)
                # contact at 0 turn iff the contact angle is below 0 (the bisection's own
                # assumption: one contact angle along the turn)
                inside = hi <= 0.0 or (lo < 0.0 and hits(0.0))
                return 0.5 * (lo + hi), inside
        inside = hits(0.0)
        if inside:                    # turn away until free
            lo, hi = -5.0, 0.0
            while hits(lo):
                hi, lo = lo, 2.0 * lo
                if lo < -180.0:
                    return -180.0, True
        else:                         # the axis on the target rim point is surely in contact
            lo, hi = 0.0, max(to_target, TOLERANCE_DEG)
            if not hits(hi):
                return to_target, False
        lo, hi = _bisect(hits, lo, hi)
        return 0.5 * (lo + hi), inside

    @staticmethod
    def _warm_bracket(hits, guess: float, to_target: float) -> tuple[float, float] | None:
        """(lo, hi) about ``guess`` with ``hits(lo)`` false and ``hits(hi)`` true, or None
        when it would leave [−90°, to_target] (then the search starts from the target)."""
        step = WARM_BRACKET_DEG
        lo, hi = guess - step, guess + step
        while hits(lo):
            lo, hi, step = lo - 2.0 * step, lo, 2.0 * step
            if lo < -90.0:
                return None
        while not hits(hi):
            lo, hi, step = hi, hi + 2.0 * step, 2.0 * step
            if hi > to_target:
                return None
        return lo, hi


def _bisect(hits, lo: float, hi: float) -> tuple[float, float]:
    """Narrow ``(lo, hi)`` (free at lo, contact at hi) to :data:`TOLERANCE_DEG`."""
    while hi - lo > TOLERANCE_DEG:
        mid = 0.5 * (lo + hi)
        if hits(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def neck_rim_clearance(gait, geometry, *, urdf: str | Path | None = None,
                       samples: int = SAMPLES, rim_width_m: float = RIM_WIDTH_M,
                       rotations: Rotation | None = None) -> ImpingementResult:
    """Neck–rim clearance over one gait cycle.

    Parameters
    ----------
    gait : hipdyn.gait.cycle.GaitCycle
    geometry : hipdyn.params.Geometry
        Head/cup radii, cup angles and convention, bearing half-angle.
    urdf : path, optional
        The URDF with the neck (default the shipped one).
    samples : int
        Uniform instants per cycle.
    rim_width_m : float
        Radial width of the rim face.
    rotations : scipy Rotation, optional
        Femur orientations to check instead of the gait's (then ``gait`` may be None).

    Returns
    -------
    ImpingementResult
    """
    if rotations is None:
        t = np.arange(samples) * (gait.period_s / samples)
        rotations = gait.rotation(t)
        period = gait.period_s
    else:
        t = np.arange(len(rotations), dtype=float)
        period = float(len(rotations))
    mats = rotations.as_matrix().reshape(-1, 3, 3)
    neck = urdf_neck(urdf)
    vertices, faces = rim_mesh(geometry, rim_width_m)
    scenes = [_Scene(n, vertices, faces) for n in neck]
    clearance = np.empty(len(mats))
    impinging = np.zeros(len(mats), dtype=bool)
    # each scene's bisection starts about the clearance extrapolated from its last two
    # instants (the motion is smooth at the sampling rate)
    history: list[list[float]] = [[] for _ in scenes]
    for i, rot in enumerate(mats):
        guesses = [h[-1] if len(h) == 1 else 2.0 * h[-1] - h[-2] if h else None
                   for h in history]
        values = [s.clearance_deg(rot, g) for s, g in zip(scenes, guesses, strict=True)]
        for h, v in zip(history, values, strict=True):
            h[:] = [*h[-1:], v[0]]
        clearance[i] = min(v[0] for v in values)
        impinging[i] = any(v[1] for v in values)
    k = int(np.argmin(clearance))
    distance = min(s.distance_m(mats[k]) for s in scenes) if not impinging[k] else 0.0
    cup = (describe(geometry.cup_inclination_deg, geometry.cup_anteversion_deg,
                    geometry.cup_angle_convention)
           + f"; bearing arc {2 * geometry.cup_half_angle_deg:g}°")
    return ImpingementResult(t, clearance, impinging, period, cup, distance * 1e3, neck)


def impingement_summary(gait, case, **kwargs) -> tuple[dict[str, float], list[str]]:
    """Summary keys and warnings for a run.

    Returns
    -------
    summary : dict
        ``min_neck_rim_clearance_deg``, ``impingement_time_fraction``.
    warnings : list of str
        One text when the range of motion impinges.
    """
    result = neck_rim_clearance(gait, case.geometry, **kwargs)
    text = result.warning()
    return result.summary(), [] if text is None else [text]


def impingement_lines(gait, geometry=None, **kwargs) -> list[str]:
    """Lines for ``hipdyn gait show`` (default cup: the founding case's)."""
    if geometry is None:
        from hipdyn.params import Geometry

        geometry = Geometry()
    return neck_rim_clearance(gait, geometry, **kwargs).lines()
