"""tactile-arm bench skin-inertia: the TacLink estimate while joint 1 turns fast, touching nothing.

In-process, the batch's modules: the world (the soft link, the gauge's skin region, 1 kHz), and
every 10 ms the TacLink renderer and estimator with the nodes' settings. Joint 1 turns away from
the gauge at ``--speed`` rad/s (the UR5e's limit is pi) for ``--duration`` s. Prints the frames
with a contact estimate, the largest f_c, and the skin's true largest inward node displacement,
its peak (the overshoot after the start) and at the end (steady speed): with no contact at all,
a contact estimate is the skin's inertia read as an indentation (issue 11, item 11).
"""

import json
import math
import sys
from dataclasses import replace


def register_bench(bsub) -> None:
    p = bsub.add_parser('skin-inertia', help='TacLink estimate while joint 1 turns fast, '
                        'touching nothing', description=__doc__.split('\n\n')[1])
    p.add_argument('--speed', type=float, default=math.pi, help='joint 1 speed, rad/s')
    p.add_argument('--duration', type=float, default=1.5, help='simulated s')
    p.add_argument('--json', default='', help='write the figures to FILE')
    p.set_defaults(bench_main=bench_skin_inertia)


def bench_skin_inertia(args) -> int:
    import numpy as np
    from tactile_arm.cli.env import ensure_ament_prefix
    from tactile_arm.experiments.collision import _TacLinkSensing, TrialConfig
    from tactile_arm.sim.world import ArmWorld, GAUGE_SKIN_REGION
    if not (0.0 < args.speed <= 10.0) or not (0.1 <= args.duration <= 60.0):
        print('tactile-arm bench skin-inertia: --speed in (0, 10] rad/s, --duration in '
              '[0.1, 60] s', file=sys.stderr)
        return 2
    ensure_ament_prefix()
    cfg = TrialConfig(seed=0)
    world = ArmWorld(replace(cfg.world, link='soft', skin_active_region=GAUGE_SKIN_REGION,
                             skin_merge_inactive=True))
    sensing = _TacLinkSensing(world, cfg)
    command = np.zeros(world.n)
    command[0] = -args.speed            # away from the gauge
    dt = world.model.opt.timestep
    frames = contacts = 0
    worst_force = 0.0
    peak = end = 0.0
    steps = int(round(args.duration / dt))
    for k in range(steps):
        world.command_velocity(command)
        world.step()
        if k % 10 != 9:
            continue
        sensing.capture(world.time)
        frames += 1
        end = sensing.true_depth()
        peak = max(peak, end)
        for _, force, _ in sensing.due(world.time + 1.0):
            f = float(np.linalg.norm(force))
            contacts += f > 0.0
            worst_force = max(worst_force, f)
    figures = {'speed_rad_s': args.speed, 'frames': frames, 'frames_with_contact': contacts,
               'worst_contact_force_N': worst_force,
               'true_depth_peak_mm': 1e3 * peak, 'true_depth_end_mm': 1e3 * end}
    print(f'joint 1 at {args.speed:.3f} rad/s away from the gauge, no contact: '
          f'{contacts} of {frames} frames with a contact estimate, worst f_c '
          f'{worst_force:.3f} N; the skin sinks by up to {1e3 * peak:.2f} mm, {1e3 * end:.2f} mm '
          f'at the end')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(figures, fh, indent=2)
    return 0
