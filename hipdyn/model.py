"""The pelvis–femur multibody model: URDF → Pinocchio, frames, KKT dynamics.

The URDF (``urdf/hip.urdf``) has a fixed pelvis (cup centre at its origin) and a
femur connected by translation x, y, z and revolutes flexion (z), adduction
(x′), internal rotation (y″).  So ``q = [e, angles]``: the first three
coordinates are exactly the head-centre position in the pelvis frame and
``M[:3, :3] = m I`` (the translations come first in the joint order, so the
femur's mass sits in the top-left block).

This module is the reference (KKT) path.  The driving constraints
``Φ(q, t) = q_rot − θ(t) = 0`` give ``Φ_q = [0 I]`` and, with Baumgarte
stabilisation, ``γ = θ̈ − 2α Φ̇ − β² Φ``; the KKT system
``[[M, Φ_qᵀ], [Φ_q, 0]] [q̈; λ] = [τ − b; γ]`` yields the accelerations and the
constraint moments λ (the hip moment needed to impose the motion, friction
moment included).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from hipdyn.errors import ModelError
from hipdyn.resources import data_dir

URDF_DIR = data_dir("urdf")  # installed package data or the checkout's urdf/
DEFAULT_URDF = URDF_DIR / "hip.urdf"
JOINT_NAMES = ("hip_tx", "hip_ty", "hip_tz", "hip_flexion", "hip_adduction", "hip_rotation")


class HipModel:
    """Pinocchio model of the pelvis–femur system.

    Parameters
    ----------
    urdf : path, optional
        URDF file; default the shipped ``urdf/hip.urdf``.
    mass_kg : float, optional
        Override of the femur mass; centre of mass unchanged, rotational
        inertia scaled by the same factor.
    gravity_m_per_s2 : (3,) array_like, optional
        Gravity in the pelvis frame.
    """

    def __init__(self, urdf: str | Path | None = None, mass_kg: float | None = None,
                 gravity_m_per_s2=(0.0, -9.81, 0.0)):
        path = Path(urdf) if urdf else DEFAULT_URDF
        if not path.is_file():
            raise ModelError(f"{path}: URDF not found; reinstall hipdyn or pass an existing file")
        try:
            self.model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{path}: Pinocchio cannot load the URDF: {exc}") from None
        names = tuple(self.model.names[1:])
        if names != JOINT_NAMES:
            raise ModelError(f"{path}: expected joints {JOINT_NAMES} in this order, got {names}")
        self.urdf = path
        self.femur_joint = self.model.getJointId("hip_rotation")
        self.head_frame = self.model.getFrameId("head_centre")
        self.cup_frame = self.model.getFrameId("cup_centre")
        inertia = self.model.inertias[self.femur_joint]
        if mass_kg is not None:
            scale = mass_kg / inertia.mass
            inertia = pin.Inertia(mass_kg, inertia.lever.copy(), inertia.inertia * scale)
            self.model.inertias[self.femur_joint] = inertia
        self.model.gravity.linear = np.asarray(gravity_m_per_s2, dtype=float)
        self.data = self.model.createData()
        self._phi_q = np.hstack([np.zeros((3, 3)), np.eye(3)])

    @property
    def mass_kg(self) -> float:
        return float(self.model.inertias[self.femur_joint].mass)

    @property
    def com_femur_m(self) -> np.ndarray:
        """Centre of mass relative to the head centre, femur frame [m]."""
        return np.array(self.model.inertias[self.femur_joint].lever)

    @property
    def gravity_m_per_s2(self) -> np.ndarray:
        return np.array(self.model.gravity.linear)

    def kkt_accelerations(self, q, v, force_head, theta_dd, phi, phi_dot,
                          baumgarte_alpha=5.0, baumgarte_beta=5.0):
        """Solve the KKT system for the prescribed-rotation femur.

        Parameters
        ----------
        q, v : numpy.ndarray, shape (6,)
            Coordinates and velocities.
        force_head : numpy.ndarray, shape (3,)
            Resultant external force on the femur at the head centre, pelvis
            frame [N] (contact, friction and applied load; gravity is in b).
        theta_dd : numpy.ndarray, shape (3,)
            Prescribed angular accelerations [rad/s²].
        phi, phi_dot : numpy.ndarray, shape (3,)
            Constraint violation and its rate (for Baumgarte stabilisation).

        Returns
        -------
        a : numpy.ndarray, shape (6,)
            Generalised accelerations.
        lam : numpy.ndarray, shape (3,)
            Constraint moments [N·m] in ``M q̈ + Φ_qᵀ λ = τ − b`` (the hip
            moments about the joint axes that impose the prescribed rotation).

        Notes
        -----
        Pinocchio's ``forwardDynamics(q, v, τ, J, γ_p)`` solves
        ``[[M, Jᵀ], [J, 0]] [a; −λ_p] = [τ − b; −γ_p]`` in C++, i.e. ``J a = −γ_p``
        and ``λ = −λ_p``.
        """
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        jac = pin.getFrameJacobian(model, data, self.head_frame, pin.LOCAL_WORLD_ALIGNED)
        tau = jac[:3].T @ force_head
        gamma = theta_dd - 2.0 * baumgarte_alpha * phi_dot - baumgarte_beta**2 * phi
        a = pin.forwardDynamics(model, data, q, v, tau, self._phi_q, -gamma)
        return a.copy(), -data.lambda_c.copy()

    def kkt_accelerations_numpy(self, q, v, force_head, theta_dd, phi, phi_dot,
                                baumgarte_alpha=5.0, baumgarte_beta=5.0):
        """The same KKT solve assembled explicitly with crba/nle and numpy (test oracle)."""
        model, data = self.model, self.data
        m_mat = pin.crba(model, data, q)
        bias = pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        jac = pin.getFrameJacobian(model, data, self.head_frame, pin.LOCAL_WORLD_ALIGNED)
        tau = jac[:3].T @ force_head
        gamma = theta_dd - 2.0 * baumgarte_alpha * phi_dot - baumgarte_beta**2 * phi
        kkt = np.zeros((9, 9))
        kkt[:6, :6] = m_mat
        kkt[:6, 6:] = self._phi_q.T
        kkt[6:, :6] = self._phi_q
        sol = np.linalg.solve(kkt, np.concatenate([tau - bias, gamma]))
        return sol[:6], sol[6:]
