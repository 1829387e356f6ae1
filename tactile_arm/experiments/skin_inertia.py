"""The TacLink estimate while joint 1 turns fast touching nothing (issue 11, item 11).

With no contact at all, a contact estimate is the skin's own inertia read as an indentation:
the nodes lag the bone when the arm accelerates (the start and the stop, at the UR5e's
acceleration) and sink towards the base axis at speed (centripetal). The batch's modules: the
world (the soft link, 1 kHz), and every 10 ms the TacLink renderer and estimator with the
force_estimator node's settings, as ``experiment table1`` runs them. Nothing here imports rclpy.
"""

from dataclasses import asdict, dataclass, replace
from typing import Dict

import numpy as np


@dataclass(frozen=True)
class SkinInertiaRun:
    speed_rad_s: float
    stop_after_s: float            # 0: never commanded to stop
    skin: str                      # 'gauge' (the batch's region) or 'full' (every node)
    frames: int
    frames_with_contact: int
    worst_contact_force_N: float
    true_depth_peak_mm: float      # the skin's largest inward node displacement over the run
    true_depth_end_mm: float       # ... at the end
    estimated_depth_peak_mm: float  # the largest d_c the estimator read (Eq. 2; onset 5 mm)

    def as_dict(self) -> Dict[str, object]:
        return asdict(self)


def run_skin_inertia(speed: float, duration: float = 1.5, stop_after: float = 0.0,
                     skin: str = 'gauge', seed: int = 0) -> SkinInertiaRun:
    """Joint 1 from rest turns away from the gauge at ``speed`` rad/s for ``duration`` s
    (commanded to stop after ``stop_after`` s when > 0), the TacLink sensed every 10 ms."""
    from tactile_arm.experiments.collision import _TacLinkSensing, TrialConfig
    from tactile_arm.sim.world import ArmWorld, GAUGE_SKIN_REGION
    if not (0.0 < speed <= 10.0) or not (0.1 <= duration <= 60.0) \
            or not (0.0 <= stop_after < duration) or skin not in ('gauge', 'full'):
        raise ValueError('need speed in (0, 10] rad/s, duration in [0.1, 60] s, stop_after in '
                         "[0, duration) s and skin 'gauge' or 'full'")
    cfg = TrialConfig(seed=seed)
    region = GAUGE_SKIN_REGION if skin == 'gauge' else None
    world = ArmWorld(replace(cfg.world, link='soft', skin_active_region=region,
                             skin_merge_inactive=region is not None))
    sensing = _TacLinkSensing(world, cfg)
    command = np.zeros(world.n)
    command[0] = -speed                 # away from the gauge
    dt = world.model.opt.timestep
    frames = contacts = 0
    worst_force = peak = end = estimated = 0.0
    steps = int(round(duration / dt))
    stop_step = int(round(stop_after / dt)) if stop_after > 0.0 else steps
    for k in range(steps):
        if k == stop_step:
            command[0] = 0.0
        world.command_velocity(command)
        world.step()
        if k % 10 != 9:
            continue
        sensing.capture(world.time)
        frames += 1
        end = sensing.true_depth()
        peak = max(peak, end)
        estimated = max(estimated, sensing.estimated_depth)
        for _, force, _ in sensing.due(world.time + 1.0):
            f = float(np.linalg.norm(force))
            contacts += f > 0.0
            worst_force = max(worst_force, f)
    return SkinInertiaRun(speed, stop_after, skin, frames, contacts, worst_force,
                          1e3 * peak, 1e3 * end, 1e3 * estimated)
