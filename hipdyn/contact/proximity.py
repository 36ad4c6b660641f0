"""coal proximity between the head and the (worn) cup mesh.

Too slow for the integrator's hot loop (every query visits every triangle: the
head's bounding volume holds the whole cup), so hipdyn uses
it where cost does not matter: as an independent check of the analytic
sphere-in-cup depth, and on the worn surfaces after geometry updates.

Sign conventions: ``penetration`` > 0 when the head passes the cup surface;
``gap`` > 0 when it is clear of it.  Both carry the facets' chord sag: a raw
mesh inscribed in the sphere overestimates the penetration by at most
:meth:`CupProximity.max_sag`.
"""

from __future__ import annotations

import coal
import numpy as np


class CupProximity:
    """Head sphere against the cup's triangle mesh.

    Parameters
    ----------
    cup : hipdyn.wear.surface.WornSurface
        The cup (pelvis frame); its current worn vertices are used (``bvh()``,
        ``directions``, ``radius_m``, ``node_radii_m``, ``faces``).  Not annotated:
        contact sits below wear in the layers (docs/architecture.md).
    head_radius_m : float
        Radius of the head sphere.
    """

    def __init__(self, cup, head_radius_m: float):
        self.cup = cup
        self.head_radius_m = float(head_radius_m)
        self._sphere = coal.Sphere(self.head_radius_m)
        self._identity = coal.Transform3s()

    def _collide(self, e: np.ndarray, margin: float = 0.0) -> list:
        req = coal.CollisionRequest(coal.CollisionRequestFlag.CONTACT, 1_000_000)
        req.security_margin = float(margin)
        res = coal.CollisionResult()
        pose = coal.Transform3s(np.eye(3), np.asarray(e, dtype=float))
        coal.collide(self.cup.bvh(), self._identity, self._sphere, pose, req, res)
        return list(res.getContacts())

    def penetration(self, e: np.ndarray) -> tuple[float, np.ndarray]:
        """Deepest penetration [m] and its contact normal (cup → head) for centre ``e``.

        Returns ``(0.0, zeros)`` when the head does not touch the mesh.  All
        colliding triangles are requested: coal returns the first ones found,
        not the deepest.
        """
        contacts = self._collide(e)
        if not contacts:
            return 0.0, np.zeros(3)
        deepest = min(contacts, key=lambda c: c.penetration_depth)
        return -float(deepest.penetration_depth), np.array(deepest.normal)

    def gap(self, e: np.ndarray) -> float:
        """Clearance [m] between the head and the mesh for a separated head centre ``e``.

        ``coal.distance`` is exact only for separated shapes; for penetration
        use :meth:`penetration`.
        """
        req = coal.DistanceRequest()
        res = coal.DistanceResult()
        pose = coal.Transform3s(np.eye(3), np.asarray(e, dtype=float))
        return float(coal.distance(self.cup.bvh(), self._identity, self._sphere, pose, req, res))

    def max_sag(self) -> float:
        """Largest distance [m] between the unworn sphere and a facet plane (chord sag)."""
        v = self.cup.directions * self.cup.radius_m
        # the sphere's facets only (the rim edge's nodes sit off the sphere)
        sphere = self.cup.node_radii_m[self.cup.faces].max(axis=1) <= self.cup.radius_m
        p = v[self.cup.faces[sphere]]
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        plane = np.abs(np.einsum("ij,ij->i", n, p[:, 0]))
        return float(self.cup.radius_m - plane.min())
