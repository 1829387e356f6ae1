"""The arm's MJCF as the estimator's model: kinematics, J_c and the model torques (paper 000).

One model is the single source of truth (docs/architecture.md): the estimator loads the same
MJCF as the simulator (``tactile_arm.resources.model_path``) into its own ``MjData`` and sets
only the arm joints from ``/joint_states``; nothing of the simulator's state is shared.

External torques
----------------
The arm's equation of motion, with ``tau_drive`` the torque each joint's drive transmits (what
the optical torque sensors measure; in the MJCF that is ``qfrc_actuator``, which includes the
drive's gravity compensation, ``actuatorgravcomp``)::

    M(q) qdd + c(q, qd) + g(q) = tau_drive + tau_passive + J_c^T F

so the generalised force of the contact force ``F`` is::

    tau_ext = J_c^T F = tau_model - tau_drive
    tau_model = M(q) qdd + c(q, qd) + g(q) - tau_passive

``c + g`` is MuJoCo's ``qfrc_bias`` (recursive Newton-Euler, ``mj_rne``), ``M qdd`` includes
the joints' armature, ``tau_passive`` is the joint damping (and springs, if any:
``mj_passive``). The drive torque *balancing* the contact is ``-tau_ext``: "measured minus model"
is ``-tau_ext`` in this sign convention, which is the one ``ForceVectorSolver``
expects (``J_c^T F = tau_ext`` with ``F`` the force the environment applies to the arm).

``qdd`` is not measured: ``acceleration.AccelerationEstimator`` differentiates the joint
velocities (optionally low-pass filtered); with ``qdd = None`` the inertial torques are neglected
(quasi-static, as the paper's slow experiment).
"""

from typing import Dict, Optional, Sequence, Tuple

import mujoco
import numpy as np

from tactile_arm.resources import model_path
from tactile_arm.skin.surface import patch_placements, PatchPlacement


class ArmModel:
    """Kinematics and dynamics of the arm joints of an MJCF, at a state set from joint states."""

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str],
                 patches: Sequence[str] = ()) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.joints = tuple(joints)
        ids = []
        for name in self.joints:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f'the model has no joint {name!r}')
            if int(model.jnt_type[jid]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                                int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f'joint {name!r} is not a hinge or slide joint')
            ids.append(jid)
        self.qpos_adr = model.jnt_qposadr[ids].copy()
        self.dof_adr = model.jnt_dofadr[ids].copy()
        self.armature = model.dof_armature[self.dof_adr].copy()
        self.placements: Dict[str, PatchPlacement] = patch_placements(model, patches)
        self._jacp = np.zeros((3, model.nv))
        self._rne = np.zeros(model.nv)
        mujoco.mj_resetData(model, self.data)
        self.set_state(self.data.qpos[self.qpos_adr], np.zeros(len(self.joints)))

    @classmethod
    def from_name(cls, name: str, joints: Sequence[str],
                  patches: Sequence[str] = ()) -> 'ArmModel':
        """Load ``models/<name>.xml`` of the installed package."""
        return cls(mujoco.MjModel.from_xml_path(str(model_path(name))), joints, patches)

    @property
    def n(self) -> int:
        return len(self.joints)

    def set_positions(self, q: np.ndarray) -> None:
        """Arm joint positions only; runs the forward kinematics (body frames), no more."""
        self.data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)

    def set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Arm joint positions and velocities; runs the kinematics (frames, com, cdof)."""
        d = self.data
        d.qpos[self.qpos_adr] = q
        d.qvel[:] = 0.0
        d.qvel[self.dof_adr] = qd
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        mujoco.mj_comVel(self.model, d)

    def body_velocity(self, body_id: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rotation body -> world, velocity of the body frame's origin, angular velocity),
        in the world, at the state set last by ``set_state``."""
        res = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body_id, res, 0)
        return self.data.xmat[body_id].reshape(3, 3).copy(), res[3:].copy(), res[:3].copy()

    def model_torques(self, qdd: Optional[np.ndarray] = None) -> np.ndarray:
        """``M qdd + c + g - tau_passive`` at the state set last (n,), N m."""
        d = self.data
        d.qacc[:] = 0.0
        with_acc = qdd is not None
        if with_acc:
            d.qacc[self.dof_adr] = qdd
        mujoco.mj_rne(self.model, d, int(with_acc), self._rne)   # M qdd + qfrc_bias
        mujoco.mj_passive(self.model, d)
        tau = self._rne[self.dof_adr] - d.qfrc_passive[self.dof_adr]
        if with_acc:
            tau = tau + self.armature * np.asarray(qdd, dtype=float)   # rotor inertia
        return tau

    def external_torques(self, tau_drive: np.ndarray,
                         qdd: Optional[np.ndarray] = None) -> np.ndarray:
        """``tau_ext = J_c^T F = tau_model - tau_drive`` (module docstring), N m."""
        return self.model_torques(qdd) - np.asarray(tau_drive, dtype=float)

    def patch_frame(self, patch: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3, columns = axes) of the patch frame."""
        p = self.placements[patch]
        body_rot = self.data.xmat[p.body_id].reshape(3, 3)
        return self.data.xpos[p.body_id] + body_rot @ p.pos_in_body, body_rot @ p.rot_in_body

    def patch_to_world(self, patch: str, points_frame: np.ndarray) -> np.ndarray:
        """Points (K, 3) in the patch frame -> world (K, 3)."""
        pos, rot = self.patch_frame(patch)
        return pos + np.asarray(points_frame, dtype=float).reshape(-1, 3) @ rot.T

    def contact_jacobian(self, patch: str, point_world: np.ndarray) -> np.ndarray:
        """J_c (3, n): translational Jacobian of a point fixed to the patch's link (mj_jac)."""
        body_id = self.placements[patch].body_id
        mujoco.mj_jac(self.model, self.data, self._jacp, None,
                      np.asarray(point_world, dtype=float).reshape(3), body_id)
        return self._jacp[:, self.dof_adr].copy()
