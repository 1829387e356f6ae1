"""The arm's scene for RViz, Foxglove and the web viewer: the MJCF's geoms posed from joint
positions, the TacLink skin coloured by displacement, the Kinotex patches' taxels coloured by
pressure, and the contact and gauge force arrows (issue 12).

Pure (no rclpy): :class:`SceneModel` turns the state into plain marker records
(:class:`MarkerSpec`); the ``scene`` node turns those into ``visualization_msgs/MarkerArray``
in frame ``world``, the ``viewer`` node into a viser scene. One MJCF is the source of the
geometry, as for the driver: the model file of the scenario, without the TacLink's skin-node
spheres (the skin is drawn from the driver's ``/sim/taclink/nodes`` instead, as it moves).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Tuple, Union

import mujoco
import numpy as np

# visualization_msgs/Marker types
ARROW, CUBE, SPHERE, CYLINDER, SPHERE_LIST = 0, 1, 2, 3, 7
SKIN_DEPTH_FULL_M = 0.010      # the skin's colour is red from this inward displacement on
TAXEL_FULL_FRACTION = 0.25     # a taxel is red from this fraction of the array's full scale on

ESTIMATE_RGBA = (1.0, 0.0, 1.0, 1.0)     # the estimated contact force (magenta: no geom has it)
TRUTH_RGBA = (0.1, 0.8, 0.2, 0.8)        # the sim's true contact force (green)
GAUGE_RGBA = (0.2, 0.4, 1.0, 1.0)        # the gauge's force (blue)


@dataclass(frozen=True)
class MarkerSpec:
    """One marker: ``ns``/``id`` name it; ``points`` and ``colors`` for lists and arrows."""

    ns: str
    id: int
    type: int
    position: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: Tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)   # w, x, y, z
    scale: Tuple[float, float, float] = (1.0, 1.0, 1.0)
    rgba: Tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    points: Optional[np.ndarray] = None          # (K, 3)
    colors: Optional[np.ndarray] = None          # (K, 4)
    delete: bool = False                         # remove a marker drawn before


def _scene_mjcf(path: Path, link_body: str, node_prefix: str) -> mujoco.MjModel:
    """The model without the skin nodes when it has a TacLink; else the model as it is."""
    from tactile_arm.taclink.skin_inertia import rigid_link_model
    model = mujoco.MjModel.from_xml_path(str(path))
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link_body) >= 0 and \
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f'{node_prefix}0') >= 0:
        return rigid_link_model(path, link_body, node_prefix)
    return model


class SceneModel:
    """Markers of one MJCF at the joint positions it is given."""

    def __init__(self, path: Union[str, Path], joints: Sequence[str],
                 link_body: str = 'taclink', node_prefix: str = 'node',
                 patches: Sequence[str] = ()) -> None:
        self.path = Path(path)
        self.model = _scene_mjcf(self.path, link_body, node_prefix)
        self.data = mujoco.MjData(self.model)
        m = self.model
        ids = []
        for name in joints:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f'{self.path.name}: no joint {name!r}')
            ids.append(jid)
        self.joints = tuple(joints)
        self._qpos = m.jnt_qposadr[ids]
        self.link_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link_body)
        gauge = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, 'gauge')
        self.gauge_site = gauge if gauge >= 0 else None
        types = {int(mujoco.mjtGeom.mjGEOM_SPHERE): SPHERE,
                 int(mujoco.mjtGeom.mjGEOM_CAPSULE): CYLINDER,
                 int(mujoco.mjtGeom.mjGEOM_CYLINDER): CYLINDER,
                 int(mujoco.mjtGeom.mjGEOM_BOX): CUBE,
                 int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): SPHERE}
        self._geoms = [(g, types[int(m.geom_type[g])]) for g in range(m.ngeom)
                       if int(m.geom_type[g]) in types and m.geom_rgba[g][3] > 0.0]
        # the Kinotex patches: each taxel's centre on its skin cylinder, in the link's frame
        from tactile_arm.skin.surface import CylinderPatch, patch_placements
        from tactile_arm.skin.taxel import TaxelArray
        self._taxels = {}
        for name, place in patch_placements(m, patches).items():    # ValueError: refused
            array = TaxelArray()
            on_mantle = CylinderPatch.for_array(name, place.radius_m).to_frame(
                array.taxel_centres_mm())
            self._taxels[name] = (place.body_id, on_mantle @ place.rot_in_body.T
                                  + place.pos_in_body, array.config.max_intensity,
                                  array.config.shape)
        mujoco.mj_forward(m, self.data)

    @property
    def patches(self) -> Tuple[str, ...]:
        return tuple(self._taxels)

    @property
    def mjcf_text(self) -> str:
        """The model file's text, for ``/robot_description``."""
        return self.path.read_text(encoding='utf-8')

    def set_positions(self, q: Sequence[float]) -> None:
        self.data.qpos[self._qpos] = np.asarray(q, dtype=float)
        mujoco.mj_kinematics(self.model, self.data)

    def link_pose(self) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        if self.link_id < 0:
            return None
        return self.data.xmat[self.link_id].reshape(3, 3), self.data.xpos[self.link_id]

    def geom_markers(self) -> List[MarkerSpec]:
        m, d = self.model, self.data
        out = []
        quat = np.zeros(4)
        for g, kind in self._geoms:
            size = m.geom_size[g]
            if kind == SPHERE:
                scale = tuple(2.0 * size) if int(m.geom_type[g]) == int(
                    mujoco.mjtGeom.mjGEOM_ELLIPSOID) else (2 * size[0],) * 3
            elif kind == CYLINDER:
                length = 2.0 * size[1] + (2.0 * size[0] if int(m.geom_type[g]) == int(
                    mujoco.mjtGeom.mjGEOM_CAPSULE) else 0.0)
                scale = (2 * size[0], 2 * size[0], length)
            else:
                scale = tuple(2.0 * size)
            mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
            out.append(MarkerSpec('links', g, kind, tuple(d.geom_xpos[g]), tuple(quat),
                                  tuple(float(s) for s in scale),
                                  tuple(float(c) for c in m.geom_rgba[g])))
        return out

    def skin_marker(self, nodes_link: np.ndarray, depths: np.ndarray,
                    radius: float = 0.004) -> Optional[MarkerSpec]:
        """The skin nodes (link frame) in the world, white at rest to red at 10 mm inward."""
        pose = self.link_pose()
        if pose is None or not len(nodes_link):
            return None
        rot, pos = pose
        points = np.asarray(nodes_link, dtype=float) @ rot.T + pos
        level = np.clip(np.asarray(depths, dtype=float) / SKIN_DEPTH_FULL_M, 0.0, 1.0)
        colors = np.column_stack([np.ones_like(level), 1.0 - level, 1.0 - level,
                                  np.ones_like(level)])
        return MarkerSpec('taclink_skin', 0, SPHERE_LIST, scale=(2 * radius,) * 3,
                          points=points, colors=colors)

    def taxel_shape(self, patch: str) -> Tuple[int, int]:
        """(rows, cols) of the patch's taxel image: (n_y, n_x)."""
        return self._taxels[patch][3]

    def taxel_positions(self, patch: str) -> np.ndarray:
        """The taxel centres of a patch in the world (n_y * n_x, 3), in the image's order."""
        body, in_body, _, _ = self._taxels[patch]
        return in_body @ self.data.xmat[body].reshape(3, 3).T + self.data.xpos[body]

    def taxel_levels(self, patch: str, image: np.ndarray) -> np.ndarray:
        """0..1 per taxel of ``/skin/<patch>/taxels`` (its intensity over a quarter of the
        array's full scale); ValueError for an image of another shape."""
        _, in_body, full, _ = self._taxels[patch]
        image = np.asarray(image, dtype=float).reshape(-1)
        if image.size != len(in_body):
            raise ValueError(f'{image.size} taxels, the patch has {len(in_body)}')
        return np.clip(image / (TAXEL_FULL_FRACTION * full), 0.0, 1.0)

    def taxel_marker(self, patch: str, image: np.ndarray,
                     radius: float = 0.006) -> MarkerSpec:
        """A patch's taxels, grey at no pressure to red (ValueError: a wrong-size image)."""
        level = self.taxel_levels(patch, image)
        colors = np.column_stack([0.6 + 0.4 * level, 0.6 * (1.0 - level),
                                  0.6 * (1.0 - level), np.ones_like(level)])
        return MarkerSpec(f'taxels_{patch}', 0, SPHERE_LIST, scale=(2 * radius,) * 3,
                          points=self.taxel_positions(patch), colors=colors)

    def gauge_axes(self) -> Optional[np.ndarray]:
        """The gauge site's axes in the world (columns; x: the gauge's push axis), or None."""
        return None if self.gauge_site is None else \
            self.data.site_xmat[self.gauge_site].reshape(3, 3).copy()

    def gauge_position(self) -> Optional[np.ndarray]:
        return None if self.gauge_site is None else self.data.site_xpos[self.gauge_site]


def skin_depths(nodes_link: np.ndarray, shift_link: np.ndarray) -> np.ndarray:
    """Each skin node's inward displacement (m, positive inward) from its rest position on the
    barrel: the radial part of (dx, dy, dz) of ``/sim/taclink/nodes`` (Eq. 1's displacement)."""
    nodes = np.asarray(nodes_link, dtype=float).reshape(-1, 3)
    shift = np.asarray(shift_link, dtype=float).reshape(-1, 3)
    radial = -nodes[:, :2] / np.maximum(np.linalg.norm(nodes[:, :2], axis=1, keepdims=True), 1e-9)
    return np.einsum('ij,ij->i', shift[:, :2], radial)


def force_arrow(ns: str, force: Optional[np.ndarray], point: Optional[np.ndarray],
                rgba: Tuple[float, float, float, float], scale_m_per_N: float = 0.1,
                min_force_N: float = 1e-6) -> MarkerSpec:
    """An arrow that ends at ``point`` along ``force`` (the force applied there: it pushes the
    arm in from outside), its length ``scale_m_per_N`` per newton; a delete when there is no
    force or no point."""
    if force is None or point is None or not np.all(np.isfinite(force)) \
            or not np.all(np.isfinite(point)) or float(np.linalg.norm(force)) < min_force_N:
        return MarkerSpec(ns, 0, ARROW, delete=True)
    end = np.asarray(point, dtype=float)
    start = end - scale_m_per_N * np.asarray(force, dtype=float)
    return MarkerSpec(ns, 0, ARROW, scale=(0.006, 0.012, 0.02), rgba=rgba,
                      points=np.stack([start, end]))
