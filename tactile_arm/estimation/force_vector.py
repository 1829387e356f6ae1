"""Contact force vector from the external joint torques and the contact point (paper 000, Sec. 3).

General solve
-------------
A force ``F`` (3,) applied by the environment at the contact point produces the generalised
joint force ``tau_ext = J_c^T F`` (what Eqs. 2-4 compute, link by link), where ``J_c`` (3 x n) is
the translational Jacobian of the contact point in the base frame, ``d p_c / d q`` (MuJoCo's
``mj_jac`` ``jacp``; ``mj_applyFT`` gives the same ``J_c^T F``). :class:`ForceVectorSolver`
solves it by least squares through the SVD of ``J_c^T``:

- force directions ``d`` with ``J_c^T d = 0`` (the null space of ``J_c^T``: directions along
  which the contact point cannot move, so the joints feel nothing) are **unobservable**; a
  singular value below ``max(min_moment_arm_m, rcond * s_max)`` counts as zero (the singular
  values are moment arms, in m);
- the returned ``force`` is the observable projection (the minimum-norm least-squares solution),
  with the unobservable basis, the residual ``tau_ext - J_c^T F``, the rank and the condition;
- optionally the unobservable components are filled from an assumption such as "no force along
  the link axis" (``assume_orthogonal_to``), which the paper makes implicitly for the upper arm.

Kinematics of the paper's arm (Fig. 3), Craig's modified DH, as Eqs. 2-4 use
-----------------------------------------------------------------------------
J1 shoulder pitch, J2 shoulder roll, J3 upper-arm yaw, J4 elbow::

    i   alpha_{i-1}   a_{i-1}   d_i    theta_i
    1       0            0       0     q1
    2     -90 deg        0       0     q2 - 90 deg
    3     -90 deg        0       L2    q3 - 90 deg
    4     -90 deg        0       0     q4

J1 and J2 intersect at the shoulder; the upper arm lies along +Y2 and J3's axis Z3 = +Y2 at
the elbow, L2 from the shoulder; J4 is perpendicular to it at the elbow; the forearm lies along
-Y4 (q4 = 0: straight arm). The contact points on the link axes are ``2P_C2 = (0, L_F2, 0)``
and ``4P_C4 = (0, -L_F4, 0)``. This table was derived from the printed Eqs. 5-7 and reproduces
all of them (checked in the tests against MuJoCo's ``mj_jac`` and against this module's
least-squares solve): Eq. 5's rotation ``1R2 = [[s2, c2, 0], [0, 0, 1], [c2, -s2, 0]]`` is
RotX(-90 deg) RotZ(q2 - 90 deg), and Eq. 7's ``F_y4`` needs the -90 deg offset on q3 (with a
zero offset, c3 and s3 trade places).

Closed forms (Eqs. 5-7), contact point on the link axis
------------------------------------------------------
- Upper arm (Eqs. 5-6): ``2n2 = 2P_C2 x 2F2 = (L_F2 F_z2, 0, -L_F2 F_x2)``, ``1n1 = 1R2 2n2``,
  so ``tau_2 = -L_F2 F_x2``, ``tau_1 = L_F2 c2 F_z2``, ``F_x2 = -tau_2 / L_F2``,
  ``F_z2 = tau_1 / (L_F2 c2)``, ``|F2| = sqrt(F_x2^2 + F_z2^2)``. ``F_y2`` (along the arm) makes no
  moment about J1 or J2: unobservable, as the paper says.
- Forearm (Eq. 7): ``F_x4 = tau_4 / L_F4``, ``F_z4 = tau_3 / (L_F4 s4)``,
  ``F_y4 = (tau_2 + F_z4 (L_F4 c3 c4 + L2 c3) + F_x4 (L_F4 s3 + L2 s3 c4)) / (L2 s3 s4)``.

Notes on the paper. Eqs. 5-7 are consistent with one frame assignment (the table above); we
found no sign or index error in them. They hold for a contact point *on the link axis*: on the
skin, at a radius r from the axis, the point has a component along X2/Z2 and the force along
the arm then does make a moment; the unobservable direction of the upper arm is then the line
from the shoulder centre through the contact point, atan(r / L_F2) away from Y2 (the general
solve handles it). Eq. 7 ignores tau_1 (4 torques, 3 unknowns) and is singular at s3 = 0 and
s4 = 0; the least-squares solve uses all four torques. The paper names the moment arms L2,
L_F2 and L_F4 only: there is no L3 in its equations (J3 and J4 meet at the elbow).
"""

from dataclasses import dataclass
import math

import numpy as np


# Force vector from J_c^T F = tau_ext --------------------------------------------------------

@dataclass(frozen=True)
class ForceVectorConfig:
    """When a direction counts as unobservable."""

    rcond: float = 1e-6             # relative to the largest singular value
    min_moment_arm_m: float = 1e-3  # a singular value (a moment arm, m) below it is zero

    def __post_init__(self) -> None:
        if not (0.0 <= self.rcond < 1.0 and self.min_moment_arm_m >= 0.0):
            raise ValueError('need 0 <= rcond < 1 and min_moment_arm_m >= 0')


@dataclass(frozen=True)
class ForceVectorEstimate:
    """Result of the least-squares solve; all vectors in the frame of ``J_c`` (the base)."""

    force: np.ndarray                 # (3,) observable projection of F (min-norm LS)
    unobservable_basis: np.ndarray    # (3, k) orthonormal; J_c^T d = 0 for each column
    residual: np.ndarray              # (n,) tau_ext - J_c^T force
    residual_norm: float
    singular_values: np.ndarray       # of J_c^T, descending (moment arms, m)
    rank: int
    condition: float                  # s_max / s_min over the observable directions
    completed_force: np.ndarray | None = None  # force with unobservable parts filled, or None

    @property
    def fully_observable(self) -> bool:
        return self.rank == 3

    @property
    def magnitude(self) -> float:
        """|force|, or |completed_force| when the unobservable part was filled."""
        f = self.force if self.completed_force is None else self.completed_force
        return float(np.linalg.norm(f))

    def unobservable_fraction(self, axes: np.ndarray | None = None) -> np.ndarray:
        """Share (0..1) of each axis (columns of ``axes``, default base axes) in the null space.

        With ``axes`` a rotation matrix whose columns are a link frame's axes in the base frame,
        1 means the axis is unobservable (upper arm: Y2), 0 that it is fully observable.
        """
        a = np.eye(3) if axes is None else np.asarray(axes, dtype=float)
        a = a / np.linalg.norm(a, axis=0, keepdims=True)
        return np.sum((self.unobservable_basis.T @ a) ** 2, axis=0)

    def unobservable_axes(self, axes: np.ndarray | None = None, tol: float = 1e-6) -> np.ndarray:
        """Boolean mask of the axes that lie in the unobservable subspace."""
        return self.unobservable_fraction(axes) >= 1.0 - tol


class ForceVectorSolver:
    """Least squares of ``J_c^T F = tau_ext`` with the unobservable directions reported."""

    def __init__(self, config: ForceVectorConfig = ForceVectorConfig()) -> None:
        self.config = config

    def solve(self, jacobian_c: np.ndarray, tau_ext: np.ndarray,
              assume_orthogonal_to: np.ndarray | None = None,
              tau_weights: np.ndarray | None = None) -> ForceVectorEstimate:
        """Solve for the contact force.

        ``jacobian_c``: (3, n) translational Jacobian of the contact point (base frame).
        ``tau_ext``: (n,) external joint torques (measured minus gravity and dynamics).
        ``assume_orthogonal_to``: (k, 3) directions the force is assumed to have no component
        along (e.g. the link axis for a frictionless probe); used only to fill the unobservable
        part, into ``completed_force``.
        ``tau_weights``: (n,) weights of the torque equations, e.g. 1 / sensor resolution.
        """
        jac = np.asarray(jacobian_c, dtype=float)
        tau = np.asarray(tau_ext, dtype=float).reshape(-1)
        if jac.ndim != 2 or jac.shape[0] != 3:
            raise ValueError(f'jacobian_c must be 3 x n, got shape {jac.shape}')
        if tau.size != jac.shape[1]:
            raise ValueError(f'tau_ext has {tau.size} joints, jacobian_c {jac.shape[1]}')
        if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(tau))):
            raise ValueError('jacobian_c and tau_ext must be finite')
        a = jac.T                                              # (n, 3): tau_ext = A F
        _, s, vt = np.linalg.svd(a, full_matrices=True)
        s_max = float(s[0]) if s.size else 0.0
        tol = max(self.config.min_moment_arm_m, self.config.rcond * s_max)
        rank = int(np.sum(s > tol))
        v_obs = vt[:rank].T                                    # (3, rank)
        null = vt[rank:].T                                     # (3, 3 - rank)
        if rank:
            a_obs = a @ v_obs
            if tau_weights is None:
                w = np.ones_like(tau)
            else:
                w = np.asarray(tau_weights, dtype=float).reshape(-1)
                if w.shape != tau.shape or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
                    raise ValueError('tau_weights must be (n,), finite and > 0')
            y, *_ = np.linalg.lstsq(w[:, None] * a_obs, w * tau, rcond=None)
            force = v_obs @ y
            condition = s_max / float(s[rank - 1])
        else:
            force = np.zeros(3)
            condition = math.inf
        residual = tau - a @ force
        completed = None
        if assume_orthogonal_to is not None:
            completed = self._complete(force, null, assume_orthogonal_to)
        return ForceVectorEstimate(
            force=force, unobservable_basis=null, residual=residual,
            residual_norm=float(np.linalg.norm(residual)), singular_values=s, rank=rank,
            condition=condition, completed_force=completed)

    @staticmethod
    def _complete(force: np.ndarray, null: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Add the null-space part that makes the force most nearly orthogonal to directions."""
        c = np.atleast_2d(np.asarray(directions, dtype=float))
        if c.shape[1] != 3 or not np.all(np.isfinite(c)):
            raise ValueError('assume_orthogonal_to must be (k, 3) and finite')
        if null.shape[1] == 0:
            return force.copy()
        alpha, *_ = np.linalg.lstsq(c @ null, -(c @ force), rcond=1e-9)
        return force + null @ alpha


# Closed forms of the paper ------------------------------------------------------------------

@dataclass(frozen=True)
class UpperArmForce:
    """Eq. 6: components in frame 2; F_y2 is not observable."""

    f_x2: float
    f_z2: float
    magnitude: float


@dataclass(frozen=True)
class ForearmForce:
    """Eq. 7: components in frame 4."""

    f_x4: float
    f_y4: float
    f_z4: float
    magnitude: float


def upper_arm_force(tau_1: float, tau_2: float, theta_2: float, l_f2: float,
                    min_sine: float = 1e-6) -> UpperArmForce:
    """Eqs. 5-6: force on the upper arm from tau_1, tau_2, theta_2 and the moment arm L_F2 (m)."""
    c2 = math.cos(theta_2)
    if not l_f2 > 0.0:
        raise ValueError('l_f2 must be > 0')
    if abs(c2) < min_sine:
        raise ValueError('singular: cos(theta_2) = 0, J1 does not see F_z2')
    f_x2 = -tau_2 / l_f2                                     # Eq. 6
    f_z2 = tau_1 / (l_f2 * c2)                               # Eq. 6
    return UpperArmForce(f_x2, f_z2, math.hypot(f_x2, f_z2))  # Eq. 6


def forearm_force(tau_2: float, tau_3: float, tau_4: float, theta_3: float, theta_4: float,
                  l_2: float, l_f4: float, min_sine: float = 1e-6) -> ForearmForce:
    """Eq. 7: force on the forearm from tau_2..tau_4, theta_3, theta_4, L2 and L_F4 (m)."""
    c3, s3 = math.cos(theta_3), math.sin(theta_3)
    c4, s4 = math.cos(theta_4), math.sin(theta_4)
    if not (l_2 > 0.0 and l_f4 > 0.0):
        raise ValueError('l_2 and l_f4 must be > 0')
    if abs(s3) < min_sine or abs(s4) < min_sine:
        raise ValueError('singular: sin(theta_3) = 0 or sin(theta_4) = 0 in Eq. 7')
    f_x4 = tau_4 / l_f4                                      # Eq. 7
    f_z4 = tau_3 / (l_f4 * s4)                               # Eq. 7
    f_y4 = (tau_2 + f_z4 * (l_f4 * c3 * c4 + l_2 * c3)
            + f_x4 * (l_f4 * s3 + l_2 * s3 * c4)) / (l_2 * s3 * s4)  # Eq. 7
    return ForearmForce(f_x4, f_y4, f_z4, math.sqrt(f_x4 ** 2 + f_y4 ** 2 + f_z4 ** 2))


# Kinematic model of the paper's arm (Fig. 3) ------------------------------------------------

def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class PaperArmKinematics:
    """The 4-DOF arm of Fig. 3 as a Craig modified-DH chain (see the module docstring).

    This pure-numpy model documents the paper's frames and checks the closed forms; the nodes
    take kinematics and J_c from the MJCF model, which must match it (same axes and offsets).
    """

    l_2: float = 0.30     # m, shoulder to elbow along Y2 (assumption: the paper gives none)

    def dh_table(self) -> tuple[tuple[float, float, float, float], ...]:
        """Rows ``(alpha_{i-1}, a_{i-1}, d_i, theta_offset_i)``, angles in rad."""
        half_pi = 0.5 * math.pi
        return ((0.0, 0.0, 0.0, 0.0),
                (-half_pi, 0.0, 0.0, -half_pi),
                (-half_pi, 0.0, self.l_2, -half_pi),
                (-half_pi, 0.0, 0.0, 0.0))

    def link_transforms(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(i-1 R i, i-1 P i)`` for i = 1..4 (rotation and origin of frame i in frame i-1)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != 4:
            raise ValueError('q must have 4 joint angles')
        out = []
        for (alpha, a, d, offset), qi in zip(self.dh_table(), q):
            rot = _rot_x(alpha) @ _rot_z(qi + offset)
            out.append((rot, np.array([a, 0.0, 0.0]) + rot @ np.array([0.0, 0.0, d])))
        return out

    def frames(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(0 R i, 0 P i)``: rotation and origin of frames 1..4 in the base frame."""
        rot, pos = np.eye(3), np.zeros(3)
        out = []
        for r_i, p_i in self.link_transforms(q):
            pos = pos + rot @ p_i
            rot = rot @ r_i
            out.append((rot, pos))
        return out

    def contact_point(self, q: np.ndarray, link: int, point_link: np.ndarray) -> np.ndarray:
        """Contact point in the base frame, from its coordinates in frame ``link`` (1..4)."""
        rot, pos = self.frames(q)[self._index(link)]
        return pos + rot @ np.asarray(point_link, dtype=float)

    def contact_jacobian(self, q: np.ndarray, link: int, point_link: np.ndarray) -> np.ndarray:
        """J_c (3 x 4) in the base frame: column i is Z_i x (p_c - o_i) for joints i <= link."""
        frames = self.frames(q)
        p_c = self.contact_point(q, link, point_link)
        jac = np.zeros((3, 4))
        for i in range(self._index(link) + 1):
            rot, pos = frames[i]
            jac[:, i] = np.cross(rot[:, 2], p_c - pos)
        return jac

    def joint_torques(self, q: np.ndarray, link: int, point_link: np.ndarray,
                      force_link: np.ndarray) -> np.ndarray:
        """Eqs. 2-4: torques of a contact force given in frame ``link`` at ``point_link``.

        Inward iteration from the last link: f_i = iR_{i+1} f_{i+1} + F_i (Eq. 3),
        n_i = iR_{i+1} n_{i+1} + P_Ci x F_i + P_{i+1} x iR_{i+1} f_{i+1} (Eq. 2),
        tau_i = n_i . Z_i (Eq. 4). Equals J_c^T F with F in the base frame.
        """
        k = self._index(link)
        transforms = self.link_transforms(q)
        f_next, n_next = np.zeros(3), np.zeros(3)
        tau = np.zeros(4)
        for i in range(3, -1, -1):
            if i < 3:
                r_next, p_next = transforms[i + 1]
            else:
                r_next, p_next = np.eye(3), np.zeros(3)
            contact_f = np.asarray(force_link, dtype=float) if i == k else np.zeros(3)
            contact_p = np.asarray(point_link, dtype=float) if i == k else np.zeros(3)
            f_i = r_next @ f_next + contact_f                                       # Eq. 3
            n_i = (r_next @ n_next + np.cross(contact_p, contact_f)
                   + np.cross(p_next, r_next @ f_next))                            # Eq. 2
            tau[i] = n_i[2]                                                         # Eq. 4
            f_next, n_next = f_i, n_i
        return tau

    @staticmethod
    def _index(link: int) -> int:
        if link not in (1, 2, 3, 4):
            raise ValueError(f'link must be 1..4, got {link}')
        return link - 1
