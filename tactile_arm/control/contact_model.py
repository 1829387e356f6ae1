"""The arm's MJCF as the controller's model: J_c at the contact point (Eq. 4), M(q) and bias.

One model is the single source of truth (docs/architecture.md): the controller loads the same
MJCF as the simulator (``tactile_arm.resources.model_path``; the link variant picks
``ur5e_taclink`` or ``ur5e_stifflink``) into its own ``MjData`` and sets only the arm joints
from ``/joint_states``. Every other degree of freedom (the TacLink's skin nodes) stays at its
rest position, so the model is the arm with an undeformed skin.

- :meth:`ArmKinematics.contact_jacobian` is J_c (3 x n): the translational Jacobian of the
  point x_c, taken as fixed to ``contact_body`` (default ``taclink``: the extended link, in both
  link variants), restricted to the arm joints (MuJoCo ``mj_jac``).
- :meth:`ArmKinematics.external_torque` is Eq. 4, tau_c = J_c^T F_c, with F_c the force on the
  arm in the world frame (the frame of ``mj_jac``'s rows).
- :meth:`ArmKinematics.dynamics` gives the tau-observer's M(q) (arm block, armature included)
  and bias(q, qd) = c(q, qd) + g(q) - tau_passive (the joints' damping) for the drive torque
  measured on ``/joint_states.effort`` (``qfrc_actuator``: servo plus gravity compensation).
  The soft model's skin nodes are held at rest here, so their own motion is not in the model.
"""

from typing import Sequence, Tuple

import mujoco
import numpy as np

from tactile_arm.resources import model_path
from tactile_arm.sim.world import SCENARIOS

DEFAULT_CONTACT_BODY = 'taclink'


class ArmKinematics:
    """Kinematics and joint-space dynamics of the arm joints of one MJCF model."""

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str],
                 contact_body: str = DEFAULT_CONTACT_BODY) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.joints = tuple(joints)
        ids = []
        for name in self.joints:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f'the model has no joint {name!r}')
            ids.append(jid)
        self.qpos_adr = model.jnt_qposadr[ids].copy()
        self.dof_adr = model.jnt_dofadr[ids].copy()
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, contact_body)
        if body < 0:
            raise ValueError(f'contact_body {contact_body!r} is not a body of the model')
        chain = set()
        b = body
        while b > 0:
            chain.update(range(model.body_dofadr[b], model.body_dofadr[b] + model.body_dofnum[b]))
            b = model.body_parentid[b]
        if not chain & set(self.dof_adr.tolist()):
            raise ValueError(f'contact_body {contact_body!r} is not moved by the arm joints')
        self.contact_body = contact_body
        self.body_id = body
        self.damping = model.dof_damping[self.dof_adr].copy()
        self._jacp = np.zeros((3, model.nv))
        self._unit = np.zeros(model.nv)
        self._column = np.zeros(model.nv)
        self._rne = np.zeros(model.nv)
        mujoco.mj_resetData(model, self.data)
        self._q = np.full(self.n, np.nan)
        self.set_joint_positions(self.data.qpos[self.qpos_adr])

    @classmethod
    def for_scenario(cls, scenario: str, link: str = 'soft',
                     contact_body: str = DEFAULT_CONTACT_BODY) -> 'ArmKinematics':
        """The model the driver simulates for ``scenario`` and ``link`` (sim.world.SCENARIOS)."""
        if scenario not in SCENARIOS:
            raise ValueError(f'unknown scenario {scenario!r}; known: {", ".join(SCENARIOS)}')
        spec = SCENARIOS[scenario]
        if link not in spec.models:
            raise ValueError(f'scenario {scenario!r} has no link {link!r}; '
                             f'known: {", ".join(spec.models)}')
        model = mujoco.MjModel.from_xml_path(str(model_path(spec.models[link])))
        return cls(model, spec.joints, contact_body)

    @property
    def n(self) -> int:
        return len(self.joints)

    def set_joint_positions(self, q: Sequence[float]) -> None:
        """Arm joint positions; runs the kinematics (frames, centres of mass, cdof)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        if np.array_equal(q, self._q):
            return
        d = self.data
        d.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        self._q = q.copy()

    def point_position(self, local_point: Sequence[float]) -> np.ndarray:
        """World position of a point given in ``contact_body``'s frame (at the current q)."""
        rot = self.data.xmat[self.body_id].reshape(3, 3)
        return self.data.xpos[self.body_id] + rot @ np.asarray(local_point, dtype=float)

    def contact_jacobian(self, q: Sequence[float], point: Sequence[float]) -> np.ndarray:
        """J_c (3, n) at the world point x_c, fixed to ``contact_body``, for joint positions q."""
        self.set_joint_positions(q)
        mujoco.mj_jac(self.model, self.data, self._jacp, None,
                      np.asarray(point, dtype=float).reshape(3), self.body_id)
        return self._jacp[:, self.dof_adr].copy()

    def external_torque(self, q: Sequence[float], force: Sequence[float],
                        point: Sequence[float]) -> np.ndarray:
        """Eq. 4: tau_c = J_c^T F_c (n,), F_c the force on the arm (world frame) at x_c."""
        f = np.asarray(force, dtype=float).reshape(3)
        if not np.any(f):
            return np.zeros(self.n)   # no force, no torque: skip the kinematics
        return self.contact_jacobian(q, point).T @ f  # Eq. 4

    def dynamics(self, q: Sequence[float], qd: Sequence[float]
                 ) -> Tuple[np.ndarray, np.ndarray]:
        """(M(q) (n, n), bias(q, qd) (n,)) of the arm joints: M qdd + bias = tau_drive + tau_ext.

        bias = c(q, qd) + g(q) + D qd (MuJoCo's ``qfrc_bias`` plus the joints' damping).
        """
        m, d = self.model, self.data
        qd = np.asarray(qd, dtype=float).reshape(-1)
        self.set_joint_positions(q)
        mujoco.mj_crb(m, d)   # M in d.qM (armature included)
        n = self.n
        mass = np.empty((n, n))
        for j, dof in enumerate(self.dof_adr):   # column j of the arm block of M
            self._unit[:] = 0.0
            self._unit[dof] = 1.0
            mujoco.mj_mulM(m, d, self._column, self._unit)
            mass[:, j] = self._column[self.dof_adr]
        d.qvel[:] = 0.0
        d.qvel[self.dof_adr] = qd
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._rne)   # c + g
        bias = self._rne[self.dof_adr] + self.damping * qd
        return mass, bias
