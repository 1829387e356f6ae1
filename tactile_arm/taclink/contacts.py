"""Contacts of a TacLink nodal depth map: depth (Eq. 2), location, force (Eq. 5).

Nodes deeper than ``node_threshold`` form regions (8-adjacency on the ring x azimuth grid,
wrapping in azimuth). A region holds one contact per peak that rises more than
``peak_prominence`` above the lowest point of the straight path to any deeper peak, so two
indenters are two contacts, not their average; a contact needs a depth of at least
``contact_threshold`` (the paper's sensing responds from about 5 mm). Per contact:

* depth d_c = max |d_i| over its nodes (Eq. 2);
* location: centroid over the skin of its nodes deeper than ``location_fraction`` d_c,
  weighted by their depth above that floor; reported on the deformed skin (pushed in by d_c)
  and on the rest skin;
* force f_c = alpha_f d_c (Eq. 5) along the inward skin normal at the location.
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import cv2
import numpy as np

from tactile_arm.taclink.geometry import BarrelGeometry

ALPHA_F = 54.3   # N/m, stiffness constant of the paper's calibration (Eq. 5)


@dataclass(frozen=True)
class Contact:
    """One contact region of the skin, in the link frame."""

    location: np.ndarray        # (3,) deformed outer skin at the contact centre
    rest_location: np.ndarray   # (3,) the same point on the undeformed skin
    normal: np.ndarray          # (3,) inward unit skin normal (direction of the force)
    depth: float                # m, contact depth d_c of this region (Eq. 2)
    force: float                # N, f_c = alpha_f d_c (Eq. 5)
    node: int                   # deepest node
    nodes: Tuple[int, ...]      # nodes of the region

    @property
    def force_vector(self) -> np.ndarray:
        """f_c along the inward skin normal (N)."""
        return self.force * self.normal


@dataclass(frozen=True)
class ContactConfig:
    """Contact segmentation and the force model."""

    alpha_f: float = ALPHA_F             # N/m, Eq. 5
    contact_threshold: float = 0.005     # m, d_c from which a region is a contact
    node_threshold: float = 0.002        # m, nodes deeper than this form regions
    peak_prominence: float = 0.003       # m, dip that separates two contacts
    location_fraction: float = 0.3       # nodes above this share of d_c locate the contact

    def __post_init__(self) -> None:
        if self.alpha_f <= 0.0:
            raise ValueError('alpha_f must be positive')
        if not 0.0 < self.node_threshold <= self.contact_threshold:
            raise ValueError('need 0 < node_threshold <= contact_threshold')
        if self.peak_prominence < 0.0:
            raise ValueError('peak_prominence must be >= 0')
        if not 0.0 <= self.location_fraction < 1.0:
            raise ValueError('location_fraction must be in [0, 1)')


class ContactExtractor:
    """Separate contacts of nodal depth maps (N,) of one barrel geometry."""

    def __init__(self, geometry: Optional[BarrelGeometry] = None,
                 config: Optional[ContactConfig] = None) -> None:
        self.geometry = geometry or BarrelGeometry()
        self.config = config or ContactConfig()
        g = self.geometry
        self.ring_z = g.ring_z()
        self.arc = float(np.mean(g.radius_at(self.ring_z))) * 2.0 * np.pi / g.n_per_ring
        self._kernel = np.ones((3, 3), np.uint8)
        self._padded = np.full((g.n_rings + 2, g.n_per_ring + 2), -np.inf, dtype=np.float32)

    def extract(self, depths: np.ndarray, threshold: Optional[float] = None
                ) -> Tuple[Contact, ...]:
        """Contacts, deepest first.

        ``threshold`` (m) replaces ``contact_threshold`` for this call (the estimator's
        release threshold while a contact is held); it must not be below ``node_threshold``.
        """
        c = self.config
        g = self.geometry
        threshold = c.contact_threshold if threshold is None else float(threshold)
        if threshold < c.node_threshold:
            raise ValueError('the contact threshold must be >= node_threshold')
        n_rings, n_spokes = g.n_rings, g.n_per_ring
        grid = np.asarray(depths, dtype=float).reshape(n_rings, n_spokes)
        if grid.max() < threshold:
            return ()
        peaks = self._peaks(grid, threshold)
        labels = _wrapped_labels(grid >= c.node_threshold)
        rows, cols = np.nonzero(labels)
        node_labels = labels[rows, cols]
        contacts: List[Contact] = []
        regions: dict = {}
        for pk in peaks:
            regions.setdefault(int(labels[pk]), []).append(pk)
        for region, region_peaks in regions.items():
            sel = node_labels == region
            r_nodes, k_nodes = rows[sel], cols[sel]
            if len(region_peaks) == 1:
                owner = np.zeros(r_nodes.size, dtype=np.int64)
            else:
                pz = self.ring_z[[p[0] for p in region_peaks]]
                pk_ = np.array([p[1] for p in region_peaks])
                dz = self.ring_z[r_nodes][:, None] - pz[None, :]
                dk = (k_nodes[:, None] - pk_[None, :] + n_spokes // 2) % n_spokes \
                    - n_spokes // 2
                owner = np.argmin(dz * dz + (self.arc * dk) ** 2, axis=1)
            for i, peak in enumerate(region_peaks):
                mine = owner == i
                contacts.append(self._contact(grid, r_nodes[mine], k_nodes[mine], peak))
        contacts.sort(key=lambda ct: -ct.depth)
        return tuple(contacts)

    def _peaks(self, grid: np.ndarray, threshold: float) -> List[Tuple[int, int]]:
        """Peaks (ring, spoke) of at least ``threshold``, deepest first, one per hill."""
        n_rings, n_spokes = grid.shape
        padded = self._padded                   # -inf border rows, wrapped columns
        centre = padded[1:-1, 1:-1]
        centre[...] = grid
        padded[1:-1, 0] = centre[:, -1]
        padded[1:-1, -1] = centre[:, 0]
        local_max = cv2.dilate(padded, self._kernel)[1:-1, 1:-1]
        cand_r, cand_k = np.nonzero((centre >= local_max) & (grid >= threshold))
        order = np.argsort(-grid[cand_r, cand_k], kind='stable')
        kept: List[Tuple[int, int]] = []
        for r, k in zip(cand_r[order].tolist(), cand_k[order].tolist()):
            # A neighbour of a kept peak (a plateau) is the same hill; others need a dip.
            if any(abs(r - kr) <= 1 and min((k - kk) % n_spokes, (kk - k) % n_spokes) <= 1
                   for kr, kk in kept):
                continue
            if all(not self._same_hill(grid, (r, k), other) for other in kept):
                kept.append((r, k))
        return kept

    def _same_hill(self, grid: np.ndarray, a: Tuple[int, int], b: Tuple[int, int]) -> bool:
        """Tell whether peaks a and b belong to one hill.

        True if the straight grid path a -> b never dips by the prominence below the lower
        of the two peaks.
        """
        n_spokes = grid.shape[1]
        dk = (b[1] - a[1] + n_spokes // 2) % n_spokes - n_spokes // 2
        dr = b[0] - a[0]
        steps = max(abs(dr), abs(dk), 1)
        floor = min(grid[a], grid[b]) - self.config.peak_prominence
        for i in range(1, steps):
            t = i / steps
            if grid[int(round(a[0] + t * dr)), int(round(a[1] + t * dk)) % n_spokes] < floor:
                return False
        return True

    def _contact(self, grid: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                 peak: Tuple[int, int]) -> Contact:
        c, g = self.config, self.geometry
        n_spokes = grid.shape[1]
        depth = float(grid[peak])                  # d_c = max |d_i| over the region (Eq. 2)
        w = grid[rows, cols] - c.location_fraction * depth
        w = np.where(w > 0.0, w, 0.0)
        total = float(w.sum())
        dk = (cols - peak[1] + n_spokes / 2) % n_spokes - n_spokes / 2
        z = float(w @ self.ring_z[rows]) / total
        phi = 2.0 * math.pi / n_spokes * (peak[1] + float(w @ dk) / total)
        cos_p, sin_p = math.cos(phi), math.sin(phi)
        u = 2.0 * z / g.length - 1.0
        r = g.radius_mid - (g.radius_mid - g.radius_end) * u * u
        slope = -4.0 * (g.radius_mid - g.radius_end) * u / g.length   # r'(z)
        # Inward normal of the surface of revolution r(z): -(cos phi, sin phi, -r'(z)).
        norm = math.sqrt(1.0 + slope * slope)
        normal = np.array([-cos_p / norm, -sin_p / norm, slope / norm])
        rest = np.array([r * cos_p, r * sin_p, z])
        nodes = tuple((rows * n_spokes + cols).tolist())     # ascending: rows, cols in order
        return Contact(location=np.array([(r - depth) * cos_p, (r - depth) * sin_p, z]),
                       rest_location=rest, normal=normal, depth=depth,
                       force=c.alpha_f * depth,               # Eq. 5
                       node=int(peak[0] * n_spokes + peak[1]), nodes=nodes)


def _wrapped_labels(mask: np.ndarray) -> np.ndarray:
    """8-connected labels (0: background) of a ring x azimuth mask that wraps in azimuth."""
    n_spokes = mask.shape[1]
    m8 = np.empty((mask.shape[0], n_spokes + 1), np.uint8)
    m8[:, :n_spokes] = mask
    m8[:, n_spokes] = mask[:, 0]
    count, lab = cv2.connectedComponents(m8, connectivity=8)
    seam = lab[:, n_spokes] != lab[:, 0]
    if seam.any():
        root = np.arange(count)

        def find(x: int) -> int:
            while root[x] != x:
                x = root[x]
            return x

        for a, b in zip(lab[seam, n_spokes], lab[seam, 0]):
            ra, rb = find(int(a)), find(int(b))
            if ra != rb:
                root[max(ra, rb)] = min(ra, rb)
        for i in range(count):
            root[i] = find(i)
        lab = root[lab]
    return lab[:, :n_spokes]


def extract_contacts(geometry: BarrelGeometry, depths: np.ndarray,
                     config: Optional[ContactConfig] = None) -> Tuple[Contact, ...]:
    """Return the contacts of one depth map (N,) (convenience)."""
    return ContactExtractor(geometry, config).extract(depths)
