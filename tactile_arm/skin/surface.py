"""A taxel patch laid on a cylindrical link: link surface <-> patch millimetres (paper 000).

The paper's skin (Sec. 2) is a flat 6x10 Kinotex sheet wrapped around each link; Eq. 1 gives the
contact point in the sheet's own millimetres. Here the sheet is developed (unrolled) onto the
link's cylinder, so the patch millimetres are

- ``x_mm``: **arc length around the link**, ``x_mm = x0_mm + 1000 r atan2(p_x, p_z)``, with
  ``x0_mm = n_x pitch_x / 2 = 64.5 mm`` on the patch's centre line;
- ``y_mm``: **distance along the link**, ``y_mm = y0_mm + 1000 p_y``, with ``y0_mm = pitch_y / 2
  = 11 mm``: the patch frame's origin is the first taxel row's centre (our reading of "at the
  first taxel row" in ``tactile_arm.sim.whole_arm_gen``);

where ``p = (p_x, p_y, p_z)`` is a point in the patch frame (site ``patch_<name>`` of the MJCF:
origin on the link axis, +y along the link, +z through the patch's centre line outward,
x = y cross z) and ``r`` is the radius of the link's skin cylinder (geom ``<name>_skin``). The
taxel grid of ``TaxelArray`` (centres ``(i + 0.5) 21.5`` mm around, ``(j + 0.5) 22`` mm along)
then covers 129 mm of arc (123 deg on the 60 mm upper arm) by 220 mm of length.

The normal force of a contact is the inward radial component of the force on the arm,
``-f . n`` with ``n = (p_x, 0, p_z) / |(p_x, 0, p_z)|`` (the skin senses pressing only; shear is
not sensed). Contacts farther than ``surface_tolerance_m`` from the cylinder's mantle (on its
flat end caps, or deep inside) are not on the skin.

The inverse, :meth:`CylinderPatch.to_frame`, puts a patch-millimetre point back on the mantle
(radius ``r``): the contact point that the estimator hands to the Jacobian.
"""

from dataclasses import dataclass
from typing import Any, Dict, Sequence

import numpy as np

from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig


@dataclass(frozen=True)
class CylinderPatch:
    """Geometry of one patch on a cylinder whose axis is the patch frame's y axis."""

    name: str
    radius_m: float                   # of the skin cylinder (MJCF geom <name>_skin)
    size_x_mm: float = 129.0          # n_x * pitch_x (TaxelArrayConfig)
    origin_x_mm: float = 64.5         # patch mm of the centre line (frame +z), size_x / 2
    origin_y_mm: float = 11.0         # patch mm of the frame origin: the first row's centre
    surface_tolerance_m: float = 0.005  # a contact farther from the mantle is not on the skin

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise ValueError(f'{self.name}: radius_m must be > 0')
        if not self.surface_tolerance_m > 0.0:
            raise ValueError(f'{self.name}: surface_tolerance_m must be > 0')

    @classmethod
    def for_array(cls, name: str, radius_m: float,
                  config: TaxelArrayConfig = TaxelArrayConfig(), **kwargs: Any) -> 'CylinderPatch':
        """The patch geometry for a taxel array: centre line in the middle, row 0 at y = 0."""
        return cls(name=name, radius_m=radius_m, size_x_mm=config.size_mm[0],
                   origin_x_mm=0.5 * config.size_mm[0], origin_y_mm=0.5 * config.pitch_y_mm,
                   **kwargs)

    def to_patch_mm(self, points_frame: np.ndarray,
                    forces_frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Contacts in the patch frame -> ``(points_mm (K, 2), normal_N (K,), on_skin (K,))``.

        ``points_frame``, ``forces_frame``: (K, 3) in m and N, the force acting on the arm.
        ``normal_N``, the pressing force, is clipped at 0 (a pulling force does not load the skin);
        ``on_skin`` is False for contacts off the mantle (their rows are still filled).
        """
        p = np.asarray(points_frame, dtype=float).reshape(-1, 3)
        f = np.asarray(forces_frame, dtype=float).reshape(-1, 3)
        if p.shape != f.shape:
            raise ValueError(f'{p.shape[0]} contact points but {f.shape[0]} forces')
        rho = np.hypot(p[:, 0], p[:, 2])
        phi = np.arctan2(p[:, 0], p[:, 2])                       # 0 on the centre line
        points_mm = np.column_stack([self.origin_x_mm + 1e3 * self.radius_m * phi,
                                     self.origin_y_mm + 1e3 * p[:, 1]])
        with np.errstate(invalid='ignore', divide='ignore'):
            normal = np.column_stack([p[:, 0] / rho, np.zeros(len(p)), p[:, 2] / rho])
        pressing = -np.einsum('ij,ij->i', f, np.nan_to_num(normal))
        on_skin = np.abs(rho - self.radius_m) <= self.surface_tolerance_m
        return points_mm, np.clip(pressing, 0.0, None), on_skin

    def to_frame(self, points_mm: np.ndarray) -> np.ndarray:
        """Patch millimetres (K, 2) -> points on the mantle in the patch frame (K, 3), m."""
        q = np.asarray(points_mm, dtype=float).reshape(-1, 2)
        phi = (q[:, 0] - self.origin_x_mm) / (1e3 * self.radius_m)
        return np.column_stack([self.radius_m * np.sin(phi),
                                (q[:, 1] - self.origin_y_mm) * 1e-3,
                                self.radius_m * np.cos(phi)])

    def outward_normal(self, points_mm: np.ndarray) -> np.ndarray:
        """Outward unit normals (K, 3) of the mantle at patch-millimetre points, patch frame."""
        q = np.asarray(points_mm, dtype=float).reshape(-1, 2)
        phi = (q[:, 0] - self.origin_x_mm) / (1e3 * self.radius_m)
        return np.column_stack([np.sin(phi), np.zeros(len(q)), np.cos(phi)])


class PatchSkin:
    """One Kinotex-like patch on its link: contacts in the patch frame -> intensity image."""

    def __init__(self, patch: CylinderPatch, array: TaxelArray) -> None:
        self.patch = patch
        self.array = array

    def image(self, points_frame: np.ndarray, forces_frame: np.ndarray) -> np.ndarray:
        """uint16 image (n_y, n_x) of the contacts (what ``/skin/<patch>/taxels`` carries)."""
        points_mm, normal, on_skin = self.patch.to_patch_mm(points_frame, forces_frame)
        return self.array.intensity(points_mm[on_skin], normal[on_skin])


@dataclass(frozen=True)
class PatchPlacement:
    """Where a patch sits in the model: its link body and the patch frame in that body."""

    name: str
    body: str                 # the link body the patch (and its skin geom) belongs to
    body_id: int
    pos_in_body: np.ndarray   # (3,) patch frame origin in the body frame
    rot_in_body: np.ndarray   # (3, 3) columns: patch frame axes in the body frame
    radius_m: float


def patch_placements(model: Any, patches: Sequence[str],
                     axis_tolerance: float = 1e-6) -> Dict[str, PatchPlacement]:
    """Read each patch's site ``patch_<name>`` and skin cylinder ``<name>_skin`` from an MjModel.

    Refuses (ValueError) a patch whose site or geom is missing, whose geom is not a cylinder on
    the same body, or whose frame is not on the cylinder's axis with +y along it.
    """
    import mujoco

    out = {}
    for name in patches:
        site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f'patch_{name}')
        geom_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f'{name}_skin')
        if site_id < 0 or geom_id < 0:
            raise ValueError(f'patch {name!r}: the model has no site patch_{name} and geom '
                             f'{name}_skin')
        if int(model.geom_type[geom_id]) != int(mujoco.mjtGeom.mjGEOM_CYLINDER):
            raise ValueError(f'patch {name!r}: geom {name}_skin is not a cylinder')
        body_id = int(model.site_bodyid[site_id])
        if int(model.geom_bodyid[geom_id]) != body_id:
            raise ValueError(f'patch {name!r}: site and skin geom are on different bodies')
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.site_quat[site_id])
        rot = rot.reshape(3, 3)
        geom_rot = np.zeros(9)
        mujoco.mju_quat2Mat(geom_rot, model.geom_quat[geom_id])
        geom_axis = geom_rot.reshape(3, 3)[:, 2]
        offset = model.site_pos[site_id] - model.geom_pos[geom_id]
        off_axis = offset - geom_axis * (offset @ geom_axis)
        if (abs(abs(rot[:, 1] @ geom_axis) - 1.0) > axis_tolerance
                or np.linalg.norm(off_axis) > 1e-6):
            raise ValueError(f'patch {name!r}: the patch frame must sit on the skin cylinder '
                             'axis with +y along it')
        out[name] = PatchPlacement(name=name, body=model.body(body_id).name, body_id=body_id,
                                   pos_in_body=model.site_pos[site_id].copy(), rot_in_body=rot,
                                   radius_m=float(model.geom_size[geom_id][0]))
    return out
