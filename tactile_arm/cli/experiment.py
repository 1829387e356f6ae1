"""tactile-arm experiment: batch experiments in-process (no ROS), one sub-command each.

``tactile-arm experiment probe-trace``: paper 000, Fig. 4: the probe slides over the upper arm
pressing with a varying force, then over the forearm; the taxel skin, torque sensors and force
estimator run over the ``ArmWorld`` sim at the nodes' rates (``WholeArmPipeline``); prints and
writes the contact-point, force-magnitude and force-direction errors against the ground truth.

The collision experiments of paper 001 (``table1``, ``damping-sweep``, ...) come from
``tactile_arm/cli/experiment_collision.py``, ``whole-arm-collision`` (the collision controller on
the whole 4-DOF arm with the taxel + torque force vector) from
``tactile_arm/cli/experiment_whole_arm.py``; another experiment is one more ``register_*``
function in ``SUBCOMMANDS``.
"""

import argparse
import json
import sys
import time
from typing import Any, Callable, Dict, List

COMMAND = 'experiment'
TARGETS = {'contact_point_error_mm': 5.0, 'force_magnitude_error_pct': 5.0,
           'force_direction_error_deg': 5.0}   # issue 3: means, forces >= 2 N


def register_probe_trace(esub) -> None:
    p = esub.add_parser(
        'probe-trace', help='paper 000, Fig. 4: probe over the upper arm, then the forearm',
        description='Batch (in-process, no ROS): the whole_arm_4dof probe slides over the upper '
        'arm while pressing with a varying force (2..10 N), then over the forearm (2..8 N); the '
        'taxel skin, torque sensor and force estimator models run at the nodes\' rates. Prints '
        'the contact-point error (mm), force-magnitude error (%%) and direction error (deg) '
        'against the ground truth for true forces >= --min-force.',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument('--json', default=None, metavar='FILE', help='write the figures as JSON')
    p.add_argument('--plot', default=None, metavar='FILE.png', help='Fig. 4-like plot')
    p.add_argument('--upper-s', type=float, default=14.0, help='seconds of trace on the upper arm')
    p.add_argument('--forearm-s', type=float, default=10.0, help='seconds on the forearm')
    p.add_argument('--min-force', type=float, default=2.0, help='N: frames counted')
    p.add_argument('--unobservable', choices=('skin_normal', 'link_axis', 'none'),
                   default='skin_normal', help='fill of the unobservable force directions')
    p.add_argument('--acceleration-filter', type=float, default=0.0, metavar='S',
                   help='low-pass time constant of the differentiated velocities (0: raw)')
    p.add_argument('--quasi-static', action='store_true',
                   help='model torques without M qdd (qdd = 0)')
    p.add_argument('--calibration', default=None, metavar='FILE',
                   help='torque calibration YAML (default: the installed one)')
    p.set_defaults(experiment_main=probe_trace_main)


def register_collision(esub) -> None:
    """The collision experiments of paper 001, defined in ``experiment_collision``."""
    try:
        from tactile_arm.cli import experiment_collision
    except ImportError:          # that part of the package is not installed
        return
    experiment_collision.add_to(esub)


def register_whole_arm_collision(esub) -> None:
    """Papers 000 + 001: the collision controller on the whole arm (``experiment_whole_arm``)."""
    from tactile_arm.cli import experiment_whole_arm
    experiment_whole_arm.add_to(esub)


# One registrar per experiment (``tactile-arm experiment <name>``).
SUBCOMMANDS: List[Callable] = [register_probe_trace, register_collision,
                               register_whole_arm_collision]


def register(subparsers) -> None:
    p = subparsers.add_parser('experiment', help='batch experiments in-process (no ROS)',
                              description='Batch experiments over the sim and the same '
                              'algorithm modules as the nodes, faster than real time.')
    esub = p.add_subparsers(dest='experiment_cmd', required=True, metavar='EXPERIMENT')
    for add in SUBCOMMANDS:
        add(esub)


def main(args) -> int:
    return args.experiment_main(args)


def run_probe_trace(upper_s: float = 14.0, forearm_s: float = 10.0, min_force: float = 2.0,
                    unobservable: str = 'skin_normal', acceleration_filter_s: float = 0.0,
                    calibration: str = None, keep_inputs: bool = False,
                    use_acceleration: bool = True):
    """Run the trace; returns ``(record, figures)``."""
    import dataclasses

    from tactile_arm.estimation.acceleration import AccelerationConfig
    from tactile_arm.experiments.probe_trace import default_plan, run_trace, trace_errors
    from tactile_arm.experiments.whole_arm_pipeline import PipelineConfig

    base = PipelineConfig()
    config = dataclasses.replace(
        base, estimator=dataclasses.replace(base.estimator, unobservable=unobservable),
        acceleration=AccelerationConfig(enabled=use_acceleration,
                                        time_constant_s=acceleration_filter_s),
        calibration_file=calibration or '')
    plan = default_plan(upper_s, forearm_s)
    start = time.perf_counter()
    record = run_trace(config, plan, keep_inputs=keep_inputs)
    wall = time.perf_counter() - start
    figures = trace_errors(record, min_force)
    sim_s = float(sum(p.duration_s for p in plan))
    figures['run'] = {'sim_s': sim_s, 'wall_s': wall, 'sim_s_per_wall_s': sim_s / wall,
                      'unobservable': unobservable, 'use_acceleration': use_acceleration,
                      'acceleration_filter_s': acceleration_filter_s}
    figures['targets'] = {k: {'mean_at_most': v, 'met': bool(figures[k]['mean'] <= v)}
                          for k, v in TARGETS.items()}
    return record, figures


def _line(label: str, stats: Dict[str, Any], unit: str) -> str:
    return (f'  {label:28s} mean {stats["mean"]:7.2f} {unit:4s} p95 {stats["p95"]:7.2f} '
            f'max {stats["max"]:7.2f}  (n={stats["n"]})')


def print_figures(figures: Dict[str, Any]) -> None:
    rows = (('contact point error', 'contact_point_error_mm', 'mm'),
            ('force magnitude error', 'force_magnitude_error_pct', '%'),
            ('force direction error', 'force_direction_error_deg', 'deg'))
    fr = figures['frames']
    print(f'probe trace: {fr["total"]} skin frames, {fr["pressed"]} with a true force >= '
          f'{figures["min_force_N"]:g} N, {fr["detected"]} detected, {fr["missed"]} missed, '
          f'{fr["false_contacts"]} false contacts')
    print('all contacts:')
    for label, key, unit in rows:
        met = figures['targets'][key]
        print(_line(label, figures[key], unit)
              + f'   target mean <= {met["mean_at_most"]:g}: {"met" if met["met"] else "MISSED"}')
    for patch, per in figures['per_patch'].items():
        print(f'{patch}:')
        for label, key, unit in rows:
            print(_line(label, per[key], unit))
        print(_line('across-link direction error', per['across_link_direction_error_deg'],
                    'deg'))
        print(_line('axial share of the force', per['axial_share_of_true_force_pct'], '%'))
    cost = figures['estimator_cost_ms_in_contact']
    run = figures['run']
    print(f'estimator cost per update (in contact): mean {cost["mean"]:.3f} ms, '
          f'p95 {cost["p95"]:.3f} ms')
    print(f'{run["sim_s"]:.1f} s simulated in {run["wall_s"]:.1f} s wall '
          f'({run["sim_s_per_wall_s"]:.1f}x real time), unobservable fill: '
          f'{run["unobservable"]}, M qdd: '
          f'{"on" if run["use_acceleration"] else "off (quasi-static)"}')


def probe_trace_main(args) -> int:
    try:
        record, figures = run_probe_trace(args.upper_s, args.forearm_s, args.min_force,
                                          args.unobservable, args.acceleration_filter,
                                          args.calibration,
                                          use_acceleration=not args.quasi_static)
    except (ValueError, FileNotFoundError) as exc:
        print(f'tactile-arm experiment probe-trace: {exc}', file=sys.stderr)
        return 2
    print_figures(figures)
    if args.plot:
        from tactile_arm.experiments.probe_trace import plot_trace
        print(f'wrote {plot_trace(record, args.plot)}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump(figures, fh, indent=2)
        print(f'wrote {args.json}')
    return 0
