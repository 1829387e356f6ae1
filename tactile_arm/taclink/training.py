"""Training data from the MuJoCo skin and the learned depth map's fit (paper 001, Sec. II-B).

The paper learns image -> nodal displacement from simulated skin data (sim2real). Here the
simulator is the MuJoCo TacLink of ``ur5e_taclink``: the gauge fixture presses the skin at
random places (the flange raised or lowered moves the contact along the link axis, wrist 3
turns the link about its axis, so the contact meets the node grid at any azimuth) to random
depths, in and out at ``press_speed``; every ``frame_every_s`` the MuJoCo node positions are
rendered (``TacLinkRenderer``), the markers detected, and the frame's per-spoke features
(``LearnedDepthMap.features``) stored with the sim's true nodal depths (Eq. 1:
depth_i = -d_i . u_i), the geometric inverse's depths for the same blobs and the true contact
centre. Presses are split by pose into training and held-out sets (no pose in both), the map
is fitted on the training presses (optionally plus synthetic indenters from
``deformation.py``), and both depth models are compared on the held-out frames.
"""

from dataclasses import dataclass
import math
import time
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from tactile_arm.taclink.calibration import GaugePress
from tactile_arm.taclink.contacts import ContactConfig, ContactExtractor
from tactile_arm.taclink.detector import detect_markers_many
from tactile_arm.taclink.estimator import TacLinkEstimator
from tactile_arm.taclink.learned import FitReport, generate_training_set, LearnedDepthMap
from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer


@dataclass(frozen=True)
class SimDataConfig:
    """Random presses of the gauge fixture into the MuJoCo skin."""

    presses: int = 120                    # one random pose and depth each
    max_depth_range: Tuple[float, float] = (0.006, 0.025)   # m, deepest point of a press
    offset_range: Tuple[float, float] = (-0.09, 0.09)       # m along the link from mid
    press_speed: float = 0.02             # m/s in and out
    frame_every_s: float = 0.02           # sim seconds between frames
    dwell_s: float = 0.1                  # at the deepest point
    held_out_fraction: float = 0.25       # of the presses, for the comparison
    seed: int = 7

    def __post_init__(self) -> None:
        lo, hi = self.max_depth_range
        if not 0.0 < lo <= hi <= 0.03:
            raise ValueError('max_depth_range must lie in (0, 0.03] m')
        if self.presses < 2 or not 0.0 < self.held_out_fraction < 1.0:
            raise ValueError('need presses >= 2 and held_out_fraction in (0, 1)')
        if self.press_speed <= 0.0 or self.frame_every_s <= 0.0 or self.dwell_s < 0.0:
            raise ValueError('press_speed and frame_every_s must be positive, dwell_s >= 0')


@dataclass
class SimDataset:
    """Frames of the MuJoCo presses."""

    features: np.ndarray        # (F, K, 4 n) float32
    depths: np.ndarray          # (F, N) true nodal depths, m
    geometric: np.ndarray       # (F, N) the geometric inverse's depths of the same blobs
    locations: np.ndarray       # (F, 3) true contact centre on the rest skin (NaN: none)
    press: np.ndarray           # (F,) press index
    held_out: np.ndarray        # (presses,) bool
    physics_steps: int = 0
    wall_s: float = 0.0

    def split(self) -> Tuple[np.ndarray, np.ndarray]:
        """Frame masks (train, test) by press."""
        test = self.held_out[self.press]
        return ~test, test


def generate_sim_dataset(config: Optional[SimDataConfig] = None,
                         model: Optional[LearnedDepthMap] = None,
                         progress: Optional[Callable[[str], None]] = None) -> SimDataset:
    """Press the MuJoCo skin at random places and depths; features and truth per frame."""
    from tactile_arm.sim.world import ArmWorld, WorldConfig

    config = config or SimDataConfig()
    model = model or LearnedDepthMap()
    geometry = model.geometry
    rng = np.random.default_rng(config.seed)
    renderer = TacLinkRenderer(geometry, model.cameras, RenderConfig(seed=config.seed))
    estimator = TacLinkEstimator(geometry, model.cameras)
    world = ArmWorld(WorldConfig(scenario='ur5e_taclink', link='soft',
                                 max_contact_force_N=1000.0))
    press = GaugePress(world)
    radial = geometry.radial_directions()
    features: List[np.ndarray] = []
    depths: List[np.ndarray] = []
    geometric: List[np.ndarray] = []
    locations: List[np.ndarray] = []
    index: List[int] = []
    started = time.perf_counter()
    held_out = np.zeros(config.presses, dtype=bool)
    held_out[rng.permutation(config.presses)[:max(1, int(round(
        config.held_out_fraction * config.presses)))]] = True

    for p in range(config.presses):
        offset = float(rng.uniform(*config.offset_range))
        wrist = float(rng.uniform(-math.pi, math.pi))
        peak = float(rng.uniform(*config.max_depth_range))
        press.place(offset, clearance=0.002, wrist_angle=wrist)
        ramp = peak / config.press_speed
        total = 2.0 * ramp + config.dwell_s

        def depth_at(t: float, ramp: float = ramp, peak: float = peak) -> float:
            if t < ramp:
                return config.press_speed * t
            if t < ramp + config.dwell_s:
                return peak
            return max(peak - config.press_speed * (t - ramp - config.dwell_s), -0.002)

        def sample(p: int = p) -> None:
            images = renderer.render_nodes(world.skin_node_positions())
            blobs = detect_markers_many(images, estimator.detector_config, estimator.rois)
            features.append(model.features(blobs))
            depths.append(-(world.skin_displacements() * radial).sum(axis=1))
            geometric.append(estimator.depth_model.nodal_depths(blobs)[0])
            truth = press.true_contact_rest_point()
            locations.append(np.full(3, np.nan) if truth is None else truth)
            index.append(p)

        press.follow(depth_at, total, config.frame_every_s, sample, 2.0 * config.press_speed)
        if progress and (p + 1) % 8 == 0:
            progress(f'{p + 1}/{config.presses} presses, {len(index)} frames, '
                     f'{time.perf_counter() - started:.0f} s')
    return SimDataset(features=np.asarray(features, dtype=np.float32),
                      depths=np.asarray(depths), geometric=np.asarray(geometric),
                      locations=np.asarray(locations), press=np.asarray(index),
                      held_out=held_out, physics_steps=press.steps,
                      wall_s=time.perf_counter() - started)


def fit_on_sim(data: SimDataset, kind: str = 'mlp', hidden: int = 128, epochs: int = 40,
               synthetic_frames: int = 0, seed: int = 1
               ) -> Tuple[LearnedDepthMap, FitReport]:
    """Fit the learned map on the training presses (plus ``synthetic_frames`` generated)."""
    train, _ = data.split()
    model = LearnedDepthMap(kind=kind, hidden=hidden, seed=seed)
    features, depths = data.features[train], data.depths[train]
    if synthetic_frames:
        extra_x, extra_y = generate_training_set(synthetic_frames, seed=seed, model=model)
        features = np.concatenate([features, extra_x])
        depths = np.concatenate([depths, extra_y])
    return model, model.fit(features, depths, epochs=epochs)


def compare_on_held_out(data: SimDataset, model: LearnedDepthMap,
                        contact: Optional[ContactConfig] = None,
                        min_depth: float = 0.0055) -> Dict[str, Dict[str, float]]:
    """Geometric inverse vs the learned map on the held-out presses' frames.

    Per model: nodal depth RMS (all held-out frames), contact depth d_c RMS and location
    error (frames whose true d_c passes ``min_depth``), missed contacts and false contacts
    (frames below 2 mm true d_c that report one).
    """
    _, test = data.split()
    geometry = model.geometry
    extractor = ContactExtractor(geometry, contact or ContactConfig())
    truth = data.depths[test]
    learned = model.predict(data.features[test])
    out = {}
    for name, predicted in (('geometric', data.geometric[test]), ('learned', learned)):
        predicted = np.clip(predicted, 0.0, None)
        deep = truth.max(axis=1) >= min_depth
        shallow = truth.max(axis=1) < 0.002
        dc_err = predicted.max(axis=1)[deep] - truth.max(axis=1)[deep]
        location, missed, false_contacts = [], 0, 0
        for k in np.flatnonzero(deep | shallow):
            contacts = extractor.extract(predicted[k])
            if shallow[k]:
                false_contacts += bool(contacts)
                continue
            where = data.locations[test][k]
            if not contacts:
                missed += 1
            elif np.all(np.isfinite(where)):
                location.append(min(np.linalg.norm(c.rest_location - where)
                                    for c in contacts))
        loc = 1e3 * np.asarray(location)
        out[name] = {
            'nodal_rmse_mm': float(1e3 * np.sqrt(np.mean((predicted - truth) ** 2))),
            'contact_depth_rmse_mm': float(1e3 * np.sqrt(np.mean(dc_err ** 2)))
            if dc_err.size else math.nan,
            'contact_depth_max_error_mm': float(1e3 * np.abs(dc_err).max())
            if dc_err.size else math.nan,
            'location_mean_mm': float(loc.mean()) if loc.size else math.nan,
            'location_p95_mm': float(np.percentile(loc, 95)) if loc.size else math.nan,
            'frames': int(test.sum()), 'contact_frames': int(deep.sum()),
            'missed_contacts': int(missed), 'false_contacts': int(false_contacts)}
    return out

