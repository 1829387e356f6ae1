"""The arm's MJCF as the controller's model: J_c at the contact point (Eq. 4), M(q) and bias.

One model is the single source of truth (docs/architecture.md): the controller loads the same
MJCF as the simulator (``tactile_arm.resources.model_path``; the link variant picks
``ur5e_taclink`` or ``ur5e_stifflink``) into its own ``MjData`` and sets only the arm joints
from ``/joint_states``. Every other degree of freedom (the TacLink's skin nodes) stays at its
rest position, so the model is the arm with an undeformed skin.

- :meth:`ArmKinematics.contact_jacobian` is J_c (3 x n): the translational Jacobian of the
  point x_c, taken as fixed to ``contact_body`` (default ``taclink``: the extended link, in both
  link variants), restricted to the arm joints (MuJoCo ``mj_jac``).
- ``contact_body='auto'`` (a skin over several links, e.g. the whole-sensitive arm of paper
  000): x_c is fixed to the arm body whose collision geoms are nearest to it (signed distance
  to each geom's surface, at the current q), so one controller handles a contact on any link.
  :meth:`ArmKinematics.contact_body_at` names the body chosen.
- :meth:`ArmKinematics.external_torque` is Eq. 4, tau_c = J_c^T F_c, with F_c the force on the
  arm in the world frame (the frame of ``mj_jac``'s rows).
- :meth:`ArmKinematics.dynamics` gives the tau-observer's M(q) (arm block, armature included)
  and bias(q, qd) = c(q, qd) + g(q) - tau_passive (the joints' damping) for the drive torque
  measured on ``/joint_states.effort`` (``qfrc_actuator``: servo plus gravity compensation).
  The soft model's skin nodes are held at rest here, so their own motion is not in the model.
"""

from pathlib import Path
from typing import Optional, Sequence, Tuple
from xml.etree import ElementTree

import mujoco
import numpy as np

from tactile_arm.resources import model_path
from tactile_arm.sim.world import SCENARIOS

DEFAULT_CONTACT_BODY = 'taclink'
AUTO_CONTACT_BODY = 'auto'      # the nearest arm body with collision geoms, per contact point


def point_geom_distance(model: mujoco.MjModel, data: mujoco.MjData, geom: int,
                        point: np.ndarray) -> float:
    """Signed distance (m) from a world point to a geom's surface (< 0 inside).

    Exact for spheres, capsules, cylinders and boxes; other shapes use their bounding sphere.
    """
    rot = data.geom_xmat[geom].reshape(3, 3)
    p = rot.T @ (np.asarray(point, dtype=float) - data.geom_xpos[geom])
    kind = int(model.geom_type[geom])
    size = model.geom_size[geom]
    if kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        return float(np.linalg.norm(p) - size[0])
    if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
        axial = min(max(p[2], -size[1]), size[1])
        return float(np.linalg.norm(p - np.array([0.0, 0.0, axial])) - size[0])
    if kind == int(mujoco.mjtGeom.mjGEOM_CYLINDER):
        radial, axial = float(np.hypot(p[0], p[1])) - size[0], abs(p[2]) - size[1]
        if radial <= 0.0 and axial <= 0.0:
            return max(radial, axial)
        return float(np.hypot(max(radial, 0.0), max(axial, 0.0)))
    if kind == int(mujoco.mjtGeom.mjGEOM_BOX):
        q = np.abs(p) - size[:3]
        outside = float(np.linalg.norm(np.maximum(q, 0.0)))
        return outside if outside > 0.0 else float(np.max(q))
    return float(np.linalg.norm(p) - model.geom_rbound[geom])


class ArmKinematics:
    """Kinematics and joint-space dynamics of the arm joints of one MJCF model."""

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str],
                 contact_body: str = DEFAULT_CONTACT_BODY,
                 dynamics_model: Optional[mujoco.MjModel] = None) -> None:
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
        self.contact_body = contact_body
        self._candidates: list = []      # (body id, its collision geom ids) for 'auto'
        self._cores: dict = {}           # body id -> its core segment (surface_normal)
        if contact_body == AUTO_CONTACT_BODY:
            for b in range(1, model.nbody):
                geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == b
                         and (model.geom_contype[g] or model.geom_conaffinity[g])]
                if geoms and self._moved_by_arm(b):
                    self._candidates.append((b, geoms))
            if not self._candidates:
                raise ValueError('contact_body auto: no body with collision geoms is moved by '
                                 'the arm joints')
            body = self._candidates[0][0]
        else:
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, contact_body)
            if body < 0:
                raise ValueError(f'contact_body {contact_body!r} is not a body of the model '
                                 f'(or {AUTO_CONTACT_BODY!r})')
            if not self._moved_by_arm(body):
                raise ValueError(f'contact_body {contact_body!r} is not moved by the arm joints')
        self.body_id = body
        # every collision geom the arm moves: the surface a contact point must lie on
        self._surface_geoms = np.array(
            [g for g in range(model.ngeom) if (model.geom_contype[g] or model.geom_conaffinity[g])
             and self._moved_by_arm(int(model.geom_bodyid[g]))], dtype=int)
        self.damping = model.dof_damping[self.dof_adr].copy()
        self._dyn = None        # (model, data, qpos and dof addresses): dynamics() on it
        if dynamics_model is not None:
            ids = [mujoco.mj_name2id(dynamics_model, mujoco.mjtObj.mjOBJ_JOINT, name)
                   for name in self.joints]
            if min(ids) < 0:
                raise ValueError('the dynamics model lacks an arm joint')
            self._dyn = (dynamics_model, mujoco.MjData(dynamics_model),
                         dynamics_model.jnt_qposadr[ids].copy(),
                         dynamics_model.jnt_dofadr[ids].copy())
        self._jacp = np.zeros((3, model.nv))
        # (the q it was taken at, (body, x_c), J_c): the control step asks twice (Eq. 4, the
        # safe speed) at one q and point
        self._last_jacobian: Optional[Tuple[np.ndarray, tuple, np.ndarray]] = None
        mujoco.mj_resetData(model, self.data)
        self._q = np.full(self.n, np.nan)
        self.set_joint_positions(self.data.qpos[self.qpos_adr])

    def _moved_by_arm(self, body: int) -> bool:
        m = self.model
        chain = set()
        while body > 0:
            chain.update(range(m.body_dofadr[body], m.body_dofadr[body] + m.body_dofnum[body]))
            body = m.body_parentid[body]
        return bool(chain & set(self.dof_adr.tolist()))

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
        path = model_path(spec.models[link])
        model = mujoco.MjModel.from_xml_path(str(path))
        dynamics = arm_dynamics_model(path, spec.joints) if model.nv > len(spec.joints) else None
        return cls(model, spec.joints, contact_body, dynamics)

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

    def _body_id(self, body: Optional[str]) -> int:
        if body is None:
            return self.body_id
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        if bid < 0:
            raise ValueError(f'{body!r} is not a body of the model')
        return bid

    def point_position(self, local_point: Sequence[float], body: Optional[str] = None
                       ) -> np.ndarray:
        """World position of a point given in the frame of ``body`` (default: the
        ``contact_body``; for 'auto' the first candidate), at the current q."""
        bid = self._body_id(body)
        rot = self.data.xmat[bid].reshape(3, 3)
        return self.data.xpos[bid] + rot @ np.asarray(local_point, dtype=float)

    def point_in_body(self, point: Sequence[float], body: Optional[str] = None) -> np.ndarray:
        """A world point in the frame of ``body`` (the inverse of :meth:`point_position`)."""
        bid = self._body_id(body)
        rot = self.data.xmat[bid].reshape(3, 3)
        return rot.T @ (np.asarray(point, dtype=float) - self.data.xpos[bid])

    def _body_at(self, point: np.ndarray) -> int:
        """The body x_c is fixed to (at the current q): ``contact_body``, or for 'auto' the
        candidate whose nearest collision geom is closest to the point."""
        if not self._candidates:
            return self.body_id
        best, best_d = self.body_id, np.inf
        for body, geoms in self._candidates:
            d = min(point_geom_distance(self.model, self.data, g, point) for g in geoms)
            if d < best_d:
                best, best_d = body, d
        return best

    def surface_distance(self, q: Sequence[float], point: Sequence[float]) -> float:
        """Distance (m) from a world point to the arm's surface (its collision geoms, the skin
        at rest), for joint positions q: > 0 outside, < 0 inside, inf without geoms. The
        bounding spheres pick the geoms near the point; those get the exact distance."""
        geoms = self._surface_geoms
        if geoms.size == 0:
            return np.inf
        self.set_joint_positions(q)
        p = np.asarray(point, dtype=float).reshape(3)
        bound = (np.linalg.norm(self.data.geom_xpos[geoms] - p, axis=1)
                 - self.model.geom_rbound[geoms])            # a lower bound of each distance
        best = np.inf
        for i in np.argsort(bound):       # nearest bound first; stop where none can be nearer
            if bound[i] >= best:
                break
            best = min(best, point_geom_distance(self.model, self.data, int(geoms[i]), p))
        return float(best)

    def _core_segment(self, body: int) -> Tuple[np.ndarray, np.ndarray]:
        """The line segment a link is built around, in the body's frame: the principal axis of
        its collision geoms (and of those of the bodies it carries on joints that are not arm
        joints, the TacLink's skin nodes), from the geoms' centres and their capsule or
        cylinder ends, spanning their projections onto it."""
        cached = self._cores.get(body)
        if cached is not None:
            return cached
        m = self.model
        arm_dofs = set(self.dof_adr.tolist())
        points = []
        for g in range(m.ngeom):
            if not (m.geom_contype[g] or m.geom_conaffinity[g]):
                continue
            b = int(m.geom_bodyid[g])
            while b > 0 and b != body:                  # carried by body, arm joints apart?
                dofs = range(m.body_dofadr[b], m.body_dofadr[b] + m.body_dofnum[b])
                if arm_dofs & set(dofs):
                    b = 0
                    break
                b = int(m.body_parentid[b])
            if b != body:
                continue
            rot = self.data.xmat[body].reshape(3, 3)
            centre = rot.T @ (self.data.geom_xpos[g] - self.data.xpos[body])
            points.append(centre)
            if int(m.geom_type[g]) in (int(mujoco.mjtGeom.mjGEOM_CAPSULE),
                                       int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
                axis = rot.T @ self.data.geom_xmat[g].reshape(3, 3)[:, 2]
                points += [centre + m.geom_size[g][1] * axis, centre - m.geom_size[g][1] * axis]
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if not len(pts):
            pts = np.zeros((1, 3))
        mean = pts.mean(axis=0)
        _, _, vt = np.linalg.svd(pts - mean, full_matrices=False)
        direction = vt[0] if len(pts) > 1 else np.zeros(3)
        s = (pts - mean) @ direction
        core = (mean + s.min() * direction, mean + s.max() * direction)
        self._cores[body] = core
        return core

    def surface_normal(self, q: Sequence[float], point: Sequence[float]) -> np.ndarray:
        """The arm's outward surface normal (unit, world) at a contact point, for joint
        positions q: away from the nearest point of the core segment (:meth:`_core_segment`)
        of the body x_c is fixed to, the normal of a link shaped like a capsule or a barrel
        around it. (The signed distance's gradient is no normal here: the TacLink's skin is a
        shell of node spheres, with the gap to the bone outside every geom.) Zeros on the
        core itself."""
        self.set_joint_positions(q)
        p = np.asarray(point, dtype=float).reshape(3)
        body = self._body_at(p)
        a, b = self._core_segment(body)
        rot = self.data.xmat[body].reshape(3, 3)
        local = rot.T @ (p - self.data.xpos[body])
        ab = b - a
        length2 = float(ab @ ab)
        t = min(max(float((local - a) @ ab) / length2, 0.0), 1.0) if length2 > 0.0 else 0.0
        out = local - (a + t * ab)
        norm = float(np.linalg.norm(out))
        if not norm > 1e-9:
            return np.zeros(3)
        return rot @ (out / norm)

    def contact_body_at(self, q: Sequence[float], point: Sequence[float]) -> str:
        """Name of the body the contact point x_c is taken as fixed to, for joint positions q."""
        self.set_joint_positions(q)
        return self.model.body(self._body_at(np.asarray(point, dtype=float).reshape(3))).name

    def contact_jacobian(self, q: Sequence[float], point: Sequence[float],
                         body: Optional[str] = None) -> np.ndarray:
        """J_c (3, n) at the world point x_c, fixed to ``contact_body`` (for 'auto': the
        nearest arm body; ``body`` names one explicitly), for joint positions q."""
        self.set_joint_positions(q)
        point = np.asarray(point, dtype=float).reshape(3)
        key = (body, point.tobytes())
        cached = self._last_jacobian
        if cached is not None and cached[0] is self._q and cached[1] == key:
            return cached[2].copy()       # the same q (the same kinematics) and point
        bid = self._body_id(body) if body is not None else self._body_at(point)
        mujoco.mj_jac(self.model, self.data, self._jacp, None, point, bid)
        jac = self._jacp[:, self.dof_adr].copy()
        self._last_jacobian = (self._q, key, jac)
        return jac.copy()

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

        bias = c(q, qd) + g(q) + D qd (MuJoCo's ``qfrc_bias`` plus the joints' damping). On
        the dynamics model when there is one (:func:`arm_dynamics_model`: every other joint
        welded at rest, the same M and bias in a fraction of the time).
        """
        qd = np.asarray(qd, dtype=float).reshape(-1)
        if self._dyn is None:
            m, d, dofs = self.model, self.data, self.dof_adr
            self.set_joint_positions(q)
        else:
            m, d, qpos, dofs = self._dyn
            d.qpos[qpos] = np.asarray(q, dtype=float).reshape(-1)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)   # M in d.qM (armature included)
        n = self.n
        mass = np.empty((n, n))
        unit, column = np.zeros(m.nv), np.zeros(m.nv)
        for j, dof in enumerate(dofs):   # column j of the arm block of M
            unit[:] = 0.0
            unit[dof] = 1.0
            mujoco.mj_mulM(m, d, column, unit)
            mass[:, j] = column[dofs]
        d.qvel[:] = 0.0
        d.qvel[dofs] = qd
        mujoco.mj_comVel(m, d)
        rne = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 0, rne)   # c + g
        bias = rne[dofs] + self.damping * qd
        return mass, bias


def arm_dynamics_model(path, joints: Sequence[str]) -> mujoco.MjModel:
    """The MJCF at ``path`` with every joint but the arm's welded at its rest position (the
    skin's nodes), and the tendons, equalities, actuators, sensors and keyframes that named
    them gone, static bodies fused into their parents: the arm's M(q) and bias(q, qd) with the
    skin at rest, as the full model gives them (ArmKinematics holds the other joints at rest).

    The MJCF is pruned as XML before MuJoCo parses it: MjSpec.delete costs about 2 ms an
    element on the soft UR5e (1128 pre-load tendons: 4 s to start the controller), the
    pruned text 30 ms.
    """
    keep = set(joints)
    root = ElementTree.parse(str(path)).getroot()
    for section in ('tendon', 'equality', 'sensor', 'keyframe'):
        for element in root.findall(section):
            root.remove(element)
    for actuators in root.findall('actuator'):
        for actuator in list(actuators):
            if actuator.get('joint') not in keep:
                actuators.remove(actuator)
    for world in root.findall('worldbody'):
        for body in world.iter():
            for joint in [c for c in body if c.tag in ('joint', 'freejoint')]:
                if joint.get('name') not in keep:
                    body.remove(joint)
    spec = mujoco.MjSpec.from_string(ElementTree.tostring(root, encoding='unicode'))
    spec.modelfiledir = str(Path(path).resolve().parent)     # relative assets as before
    spec.compiler.fusestatic = True
    return spec.compile()
