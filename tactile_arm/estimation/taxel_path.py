"""The taxel + torque path of the force estimator (paper 000, Secs. 2-3).

Per update, from one intensity image per patch, the arm's joint state and the measured joint
torques:

1. Contact regions by the paper's watershed rule and their centre of gravity in patch mm
   (Eq. 1, ``WatershedSegmenter``); a region whose intensity sum is below
   ``min_region_sum`` is not a contact.
2. The centroid on the link surface (``CylinderPatch.to_frame``: arc length around, distance
   along), then in the world frame through the MJCF's kinematics at the measured ``q``.
3. External torques ``tau_ext = tau_model(q, qd, qdd) - tau_measured`` (``ArmModel``).
4. The force vector from ``J_c^T F = tau_ext`` (``ForceVectorSolver``), with ``J_c`` the
   Jacobian of the contact point (``mj_jac``). The paper's method has one contact: with several
   regions the force is solved at the strongest one (largest intensity sum, over all patches);
   all regions are reported.
5. Unobservable directions (the upper arm's: the line from the shoulder through the contact
   point, close to Y2, Sec. 3) are reported, and filled according to ``unobservable``:

   - ``'skin_normal'`` (default): the skin's own reading of the pressing force closes the
     system. The normal force ``F_n`` is the least-squares amplitude of the spread kernel
     centred on the region's centroid (a matched filter over the region's and the unlabelled
     taxels, saturated taxels left out): ``F_n = sum(I_i k_i) / sum(k_i^2)`` with ``k_i`` the
     counts per newton the skin model puts on taxel i. Then the null-space part ``alpha`` of
     ``F = F_obs + N alpha`` is the weighted least squares of two equations: the skin's,
     ``n . F = -F_n`` (weight ``1 / skin_force_std_N``), and a weak prior of no force along
     the link axis (weight ``1 / axial_force_std_N``) that decides only where the skin cannot
     (its normal is orthogonal to the unobservable direction). This recovers friction along
     the upper arm, which the joints cannot feel.
   - ``'link_axis'``: assume no force along the link axis (frictionless contact: a normal force
     on a cylinder is perpendicular to its axis). Friction along the axis is then lost.
   - ``'none'``: the observable projection only (minimum-norm least squares).
"""

from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, TYPE_CHECKING

import numpy as np

from tactile_arm.estimation.force_vector import (
    ForceVectorConfig, ForceVectorEstimate, ForceVectorSolver)
from tactile_arm.skin.segmentation import ContactRegion, WatershedConfig, WatershedSegmenter
from tactile_arm.skin.surface import CylinderPatch
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

if TYPE_CHECKING:
    from tactile_arm.estimation.arm_model import ArmModel

UNOBSERVABLE_FILLS = ('skin_normal', 'link_axis', 'none')


@dataclass(frozen=True)
class TaxelPathConfig:
    """Parameters of the taxel path (the node's ``taxel_*`` parameters)."""

    taxels: TaxelArrayConfig = TaxelArrayConfig()
    watershed: WatershedConfig = WatershedConfig()
    min_region_sum: float = 100.0        # counts; about 0.2 N at 500 counts/N
    unobservable: str = 'skin_normal'    # how to fill the unobservable part (module docstring)
    skin_force_std_N: float = 0.05       # trust in the skin's normal force (its noise, N)
    axial_force_std_N: float = 2.0       # prior on the force along the link axis (N)
    force: ForceVectorConfig = ForceVectorConfig()
    torque_weights: Optional[tuple[float, ...]] = None   # per joint, e.g. 1 / resolution

    def __post_init__(self) -> None:
        if self.unobservable not in UNOBSERVABLE_FILLS:
            raise ValueError(f'unobservable must be one of {UNOBSERVABLE_FILLS}')
        if not (self.skin_force_std_N > 0.0 and self.axial_force_std_N > 0.0):
            raise ValueError('skin_force_std_N and axial_force_std_N must be > 0')
        if not self.min_region_sum >= 0.0:
            raise ValueError('min_region_sum must be >= 0')


@dataclass(frozen=True)
class PatchRegion:
    """One contact region of one patch, with its centre of gravity on the link."""

    patch: str
    region: ContactRegion
    point_mm: tuple[float, float]   # Eq. 1, patch mm (x around, y along)
    point_frame: np.ndarray         # (3,) on the mantle, patch frame, m
    point_world: np.ndarray         # (3,) world frame, m
    normal_force_N: float           # the skin's pressing force (matched filter), N

    @property
    def intensity_sum(self) -> float:
        return self.region.centre.sum_f


@dataclass(frozen=True)
class TaxelEstimate:
    """Result of one update: regions, and the contact force at the strongest one."""

    regions: List[PatchRegion]
    labels: Dict[str, np.ndarray]              # per patch, int32 label image (0 = none)
    tau_ext: np.ndarray                        # (n,) J_c^T F, N m
    contact: Optional[PatchRegion] = None      # where the force is solved
    force_world: np.ndarray = field(default_factory=lambda: np.zeros(3))
    solve: Optional[ForceVectorEstimate] = None

    @property
    def in_contact(self) -> bool:
        return self.contact is not None


class TaxelContactEstimator:
    """Regions (watershed + Eq. 1) -> contact point on the link -> force from the torques."""

    def __init__(self, arm: 'ArmModel', config: TaxelPathConfig = TaxelPathConfig()) -> None:
        self.arm = arm
        self.config = config
        self.segmenter = WatershedSegmenter(config.watershed)
        self.solver = ForceVectorSolver(config.force)
        self._grid = TaxelArray(config.taxels)
        self.x_mm, self.y_mm = self._grid.taxel_x_mm, self._grid.taxel_y_mm
        self.patches = {name: CylinderPatch.for_array(name, p.radius_m, config.taxels)
                        for name, p in arm.placements.items()}
        self.weights = (None if config.torque_weights is None
                        else np.asarray(config.torque_weights, dtype=float))

    @property
    def image_shape(self) -> tuple[int, int]:
        return self.config.taxels.shape

    def update(self, images: Mapping[str, np.ndarray], q: np.ndarray, qd: np.ndarray,
               tau_measured: np.ndarray, qdd: Optional[np.ndarray] = None) -> TaxelEstimate:
        """One estimate from the images of (some of) the patches and the arm's state."""
        self.arm.set_state(q, qd)
        tau_ext = self.arm.external_torques(tau_measured, qdd)
        regions: List[PatchRegion] = []
        labels: Dict[str, np.ndarray] = {}
        for patch, image in images.items():
            found, labels[patch] = self.patch_regions(patch, image)
            regions.extend(found)
        if not regions:
            return TaxelEstimate(regions=regions, labels=labels, tau_ext=tau_ext)
        contact = max(regions, key=lambda r: r.intensity_sum)
        jac = self.arm.contact_jacobian(contact.patch, contact.point_world)
        solve = self.solver.solve(jac, tau_ext, tau_weights=self.weights)   # J_c^T F = tau_ext
        force = self.fill_unobservable(contact, solve)
        return TaxelEstimate(regions=regions, labels=labels, tau_ext=tau_ext, contact=contact,
                             force_world=force, solve=solve)

    def fill_unobservable(self, contact: PatchRegion, solve: ForceVectorEstimate) -> np.ndarray:
        """The force with its unobservable part filled as ``config.unobservable`` says."""
        null = solve.unobservable_basis
        if null.shape[1] == 0 or self.config.unobservable == 'none':
            return solve.force
        _, rot = self.arm.patch_frame(contact.patch)
        axis = rot[:, 1]                                             # patch +y: the link axis
        if self.config.unobservable == 'link_axis':
            alpha, *_ = np.linalg.lstsq((axis @ null)[None], [-(axis @ solve.force)],
                                        rcond=1e-9)
            return solve.force + null @ alpha
        normal = rot @ self.patches[contact.patch].outward_normal(
            np.array([contact.point_mm]))[0]
        w_skin = 1.0 / self.config.skin_force_std_N
        w_axis = 1.0 / self.config.axial_force_std_N
        a = np.vstack([w_skin * (normal @ null), w_axis * (axis @ null)])
        b = np.array([w_skin * (-contact.normal_force_N - normal @ solve.force),
                      w_axis * (-(axis @ solve.force))])
        alpha, *_ = np.linalg.lstsq(a, b, rcond=None)
        return solve.force + null @ alpha

    def patch_regions(self, patch: str,
                      image: np.ndarray) -> tuple[List[PatchRegion], np.ndarray]:
        """Regions of one patch image (state set by ``update`` / ``arm.set_state``)."""
        geometry = self.patches[patch]
        f = np.asarray(image, dtype=float)
        labels = np.zeros(self.image_shape, dtype=np.int32)
        regions = self.segmenter.contact_regions(f, self.x_mm, self.y_mm)
        for region in regions:
            labels[region.mask] = region.label
        found = []
        for region in regions:
            if region.centre.sum_f < self.config.min_region_sum:
                continue
            point_mm = region.contact_point                              # Eq. 1
            point_frame = geometry.to_frame(np.array([point_mm]))[0]
            point_world = self.arm.patch_to_world(patch, point_frame)[0]
            usable = ((labels == 0) | region.mask) & (f < self.config.taxels.max_intensity)
            found.append(PatchRegion(patch=patch, region=region, point_mm=point_mm,
                                     point_frame=point_frame, point_world=point_world,
                                     normal_force_N=self.normal_force(f, point_mm, usable)))
        return found, labels

    def normal_force(self, image: np.ndarray, point_mm: tuple[float, float],
                     usable: np.ndarray) -> float:
        """Pressing force (N) that best explains the image at the centroid: matched filter."""
        k = self.config.taxels.counts_per_newton * self._grid.taxel_load(
            np.array([point_mm]), np.array([1.0]))                 # counts per N per taxel
        k = np.where(usable, k, 0.0)
        kk = float((k * k).sum())
        return float((k * image).sum()) / kk if kk > 0.0 else 0.0
