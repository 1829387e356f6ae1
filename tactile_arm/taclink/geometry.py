"""Geometry of the TacLink barrel skin: node layout, markers, bone (paper 001, Sec. II-A).

Link frame: origin on the barrel axis at the cam0 end (the flange mount), +z along the axis
towards cam1 at z = ``length``. The skin is a surface of revolution r(z) (a barrel: widest in
the middle); its nodes sit on rings, evenly spread in angle, and the white markers lie on the
inner surface under each node. Each node moves along its inward radial direction, bounded by the
inner rigid bone: the depth limit at a node is r(z) - bone_radius (about 25 mm in the middle,
where the paper's force reaches about 1.5 N).
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BarrelGeometry:
    """Barrel skin of revolution with ``n_rings`` x ``n_per_ring`` nodes."""

    length: float = 0.26          # m, skin length along the axis (paper: about 260 mm)
    radius_mid: float = 0.0535    # m, outer radius in the middle (paper: about 107 mm diameter)
    radius_end: float = 0.042     # m, outer radius at both ends (the camera mounts)
    skin_thickness: float = 0.003  # m, markers lie on the inner surface
    bone_radius: float = 0.0255   # m, inner rigid bone: bounds the depth at about 25 mm
    n_rings: int = 16
    n_per_ring: int = 24

    def __post_init__(self) -> None:
        if not (0.0 < self.bone_radius < self.radius_end - self.skin_thickness
                and self.radius_end <= self.radius_mid):
            raise ValueError('need 0 < bone_radius < radius_end - skin_thickness and '
                             'radius_end <= radius_mid')
        if self.n_rings < 2 or self.n_per_ring < 3 or self.length <= 0.0:
            raise ValueError('need n_rings >= 2, n_per_ring >= 3 and length > 0')

    @property
    def n_nodes(self) -> int:
        return self.n_rings * self.n_per_ring

    def radius_at(self, z) -> np.ndarray:
        """Outer radius of the skin at axial position z (parabolic barrel profile)."""
        u = 2.0 * np.asarray(z, dtype=float) / self.length - 1.0
        return self.radius_mid - (self.radius_mid - self.radius_end) * u * u

    def surface_area(self, samples: int = 2001) -> float:
        """Outer area of the barrel skin (m^2): the surface of revolution of ``radius_at``,
        integral of 2 pi r(z) sqrt(1 + r'(z)^2) dz over the length (trapezoidal rule)."""
        z = np.linspace(0.0, self.length, samples)
        r = self.radius_at(z)
        slope = 4.0 * (self.radius_mid - self.radius_end) * (2.0 * z / self.length - 1.0) \
            / self.length                                    # -dr/dz of the parabolic profile
        f = 2.0 * np.pi * r * np.sqrt(1.0 + slope * slope)
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(z)))

    def ring_z(self) -> np.ndarray:
        """Axial positions of the rings, evenly spaced, clear of the rigid end mounts."""
        return self.length * (np.arange(self.n_rings) + 0.5) / self.n_rings

    def node_phi(self) -> np.ndarray:
        """Azimuth of each node in the link frame (rad), ring-major order."""
        phi = 2.0 * np.pi * np.arange(self.n_per_ring) / self.n_per_ring
        return np.tile(phi, self.n_rings)

    def node_z(self) -> np.ndarray:
        return np.repeat(self.ring_z(), self.n_per_ring)

    def radial_directions(self) -> np.ndarray:
        """Unit outward radial direction of each node (N, 3), perpendicular to the axis."""
        phi = self.node_phi()
        return np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)

    def node_rest_positions(self) -> np.ndarray:
        """Rest positions x_i^o of the outer-surface nodes (N, 3) in the link frame (Eq. 1)."""
        z = self.node_z()
        return self.radial_directions() * self.radius_at(z)[:, None] + np.stack(
            [np.zeros_like(z), np.zeros_like(z), z], axis=1)

    def marker_rest_positions(self) -> np.ndarray:
        """Rest positions of the markers on the inner skin surface (N, 3)."""
        z = self.node_z()
        r = self.radius_at(z) - self.skin_thickness
        return self.radial_directions() * r[:, None] + np.stack(
            [np.zeros_like(z), np.zeros_like(z), z], axis=1)

    def max_depth(self) -> np.ndarray:
        """Depth at which each node meets the bone (N,), in m."""
        return self.radius_at(self.node_z()) - self.skin_thickness - self.bone_radius
