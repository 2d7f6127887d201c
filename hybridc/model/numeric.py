"""Numerical kinematics and dynamics with pinocchio: the independent path the generated code is checked
against, and the evaluator for initial guesses and verification."""
from __future__ import annotations

import numpy as np
import pinocchio as pin


class PinocchioModel:
    def __init__(self, mb, gravity: float = 9.81):
        self.mb = mb
        self.model = mb.pin_model.copy()
        self.model.gravity.linear = np.array([0.0, 0.0, -gravity])
        self.data = self.model.createData()  # our dq is pinocchio's v (1-DOF joints, composite base)

    def q(self, q):
        return self.mb.to_pinocchio_q(np.asarray(q, dtype=float))

    def frame(self, link: str) -> int:
        return self.model.getFrameId(link)

    def point(self, q, link: str, offset) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q(q))
        m = self.data.oMf[self.frame(link)]
        return m.translation + m.rotation @ np.asarray(offset, dtype=float)

    def link_rotation(self, q, link: str) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q(q))
        return self.data.oMf[self.frame(link)].rotation.copy()

    def point_jacobian(self, q, link: str, offset) -> np.ndarray:
        """3 x n Jacobian of a point's world position."""
        pq = self.q(q)
        pin.computeJointJacobians(self.model, self.data, pq)
        pin.framesForwardKinematics(self.model, self.data, pq)
        fid = self.frame(link)
        jac = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = self.data.oMf[fid].rotation @ np.asarray(offset, dtype=float)
        # velocity of the point = v_frame + ω × r
        return jac[:3] - skew(r) @ jac[3:]

    def point_acceleration_bias(self, q, dq, link: str, offset) -> np.ndarray:
        """J̇ dq of a point: its classical acceleration at zero joint acceleration."""
        pq = self.q(q)
        pin.forwardKinematics(self.model, self.data, pq, np.asarray(dq, float), np.zeros(self.mb.n))
        pin.updateFramePlacements(self.model, self.data)
        fid = self.frame(link)
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        vel = pin.getFrameVelocity(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = self.data.oMf[fid].rotation @ np.asarray(offset, dtype=float)
        w = vel.angular
        return acc.linear + np.cross(acc.angular, r) + np.cross(w, np.cross(w, r))

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        return pin.rnea(self.model, self.data, self.q(q), np.asarray(dq, float), np.asarray(ddq, float)).copy()

    def mass_matrix(self, q) -> np.ndarray:
        m = pin.crba(self.model, self.data, self.q(q))
        return np.triu(m) + np.triu(m, 1).T

    def bias(self, q, dq) -> np.ndarray:
        return pin.nonLinearEffects(self.model, self.data, self.q(q), np.asarray(dq, float)).copy()


def skew(v) -> np.ndarray:
    """[v]x: the matrix of the cross product v × ."""
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
