"""Synthetic skin deformations: indenters pressing into the TacLink barrel (pure numpy).

A stand-in for the MuJoCo skin while it is being built, for tests and for a first training set
of the data-driven estimator. An indenter pressing normal to the skin at (z, phi) to a depth D
pushes each node inward along its radial direction by D k(s), where s is the node's distance
over the rest surface from the contact point and k is a smooth raised-cosine bump of support
``spread_radius``; the inner bone bounds every node at ``geometry.max_depth()``. Several
indenters combine by the deepest push at each node.

Nodal displacement (Eq. 1): d_i = x_i - x_i^o = -depth_i u_i, with u_i the outward radial
direction of node i.
"""

from dataclasses import dataclass
from typing import Iterable, Optional, Sequence, Tuple

import numpy as np

from tactile_arm.taclink.geometry import BarrelGeometry


@dataclass(frozen=True)
class Indentation:
    """One indenter pressed normal to the skin."""

    z: float                       # m, axial position of the contact centre (link frame)
    phi: float                     # rad, azimuth of the contact centre
    depth: float                   # m, commanded depth at the centre (before the bone bound)
    spread_radius: float = 0.03    # m, surface distance at which the push falls to zero

    def rest_point(self, geometry: BarrelGeometry) -> np.ndarray:
        """Contact centre on the undeformed outer skin (link frame)."""
        r = float(geometry.radius_at(self.z))
        return np.array([r * np.cos(self.phi), r * np.sin(self.phi), self.z])

    def normal(self) -> np.ndarray:
        """Inward skin normal at the contact (the force direction)."""
        return -np.array([np.cos(self.phi), np.sin(self.phi), 0.0])


def surface_distance(geometry: BarrelGeometry, z: float, phi: float) -> np.ndarray:
    """Approximate distance (N,) over the rest skin from (z, phi) to every node."""
    dz = geometry.node_z() - z
    dphi = np.angle(np.exp(1j * (geometry.node_phi() - phi)))
    r = 0.5 * (geometry.radius_at(geometry.node_z()) + geometry.radius_at(z))
    return np.hypot(dz, r * dphi)


def nodal_depths(geometry: BarrelGeometry, indentations: Iterable[Indentation]) -> np.ndarray:
    """Inward depth (N,) of every node under the indenters, bounded by the bone (m)."""
    depth = np.zeros(geometry.n_nodes)
    for ind in indentations:
        s = surface_distance(geometry, ind.z, ind.phi)
        bump = np.where(s < ind.spread_radius,
                        0.5 * (1.0 + np.cos(np.pi * s / ind.spread_radius)), 0.0)
        depth = np.maximum(depth, ind.depth * bump)
    return np.minimum(depth, geometry.max_depth())


def displacements_from_depths(geometry: BarrelGeometry, depths: np.ndarray) -> np.ndarray:
    """Nodal displacements d_i (N, 3) of inward radial depths (Eq. 1)."""
    return -np.asarray(depths, dtype=float)[:, None] * geometry.radial_directions()


def deformed_markers(geometry: BarrelGeometry, depths: np.ndarray) -> np.ndarray:
    """Marker positions (N, 3) on the inner skin after the nodes moved by ``depths``."""
    return geometry.marker_rest_positions() + displacements_from_depths(geometry, depths)


def markers_from_nodes(geometry: BarrelGeometry, nodes: np.ndarray) -> np.ndarray:
    """Marker positions (N, 3) under outer-skin node positions x_i (N, 3).

    The skin is thin: each marker moves with its node, by d_i = x_i - x_i^o (Eq. 1).
    """
    nodes = np.asarray(nodes, dtype=float)
    if nodes.shape != (geometry.n_nodes, 3):
        raise ValueError(f'need node positions ({geometry.n_nodes}, 3), got {nodes.shape}')
    return geometry.marker_rest_positions() + (nodes - geometry.node_rest_positions())


def true_contact_depth(geometry: BarrelGeometry, indentation: Indentation) -> float:
    """Depth of the skin at the indenter's centre, bounded by the bone there (m)."""
    bound = float(geometry.radius_at(indentation.z)) - geometry.skin_thickness \
        - geometry.bone_radius
    return min(indentation.depth, bound)


def random_indentations(rng: np.random.Generator, geometry: BarrelGeometry, count: int = 1,
                        depth_range: Tuple[float, float] = (0.0, 0.025),
                        spread_range: Tuple[float, float] = (0.025, 0.04),
                        z_margin: float = 0.02, min_separation: float = 0.09,
                        ) -> Tuple[Indentation, ...]:
    """``count`` random indenters, centres at least ``min_separation`` apart over the skin."""
    result = []
    for _ in range(1000):
        if len(result) == count:
            break
        ind = Indentation(z=float(rng.uniform(z_margin, geometry.length - z_margin)),
                          phi=float(rng.uniform(-np.pi, np.pi)),
                          depth=float(rng.uniform(*depth_range)),
                          spread_radius=float(rng.uniform(*spread_range)))
        if all(_centre_distance(geometry, ind, other) >= min_separation for other in result):
            result.append(ind)
    if len(result) < count:
        raise ValueError('could not place the indenters that far apart')
    return tuple(result)


def _centre_distance(geometry: BarrelGeometry, a: Indentation, b: Indentation) -> float:
    r = float(geometry.radius_at(0.5 * (a.z + b.z)))
    dphi = float(np.angle(np.exp(1j * (a.phi - b.phi))))
    return float(np.hypot(a.z - b.z, r * dphi))


def generate_dataset(geometry: BarrelGeometry, n_samples: int, seed: int = 0,
                     max_contacts: int = 2, no_contact_fraction: float = 0.1,
                     depth_range: Tuple[float, float] = (0.0, 0.025),
                     spread_range: Tuple[float, float] = (0.025, 0.04)
                     ) -> Tuple[np.ndarray, Sequence[Tuple[Indentation, ...]]]:
    """Random nodal depths (n_samples, N) and the indenters behind each sample.

    A ``no_contact_fraction`` of the samples is the undeformed skin; the others hold one to
    ``max_contacts`` indenters.
    """
    rng = np.random.default_rng(seed)
    depths = np.zeros((n_samples, geometry.n_nodes))
    scenes = []
    for k in range(n_samples):
        if rng.uniform() < no_contact_fraction:
            scenes.append(())
            continue
        count = int(rng.integers(1, max_contacts + 1))
        inds = random_indentations(rng, geometry, count, depth_range, spread_range)
        depths[k] = nodal_depths(geometry, inds)
        scenes.append(inds)
    return depths, scenes


def single_indentation_depths(geometry: BarrelGeometry, z: float, phi: float, depth: float,
                              spread_radius: Optional[float] = None) -> np.ndarray:
    """Return the nodal depths (N,) of one indenter (convenience)."""
    ind = Indentation(z=z, phi=phi, depth=depth) if spread_radius is None else \
        Indentation(z=z, phi=phi, depth=depth, spread_radius=spread_radius)
    return nodal_depths(geometry, [ind])
