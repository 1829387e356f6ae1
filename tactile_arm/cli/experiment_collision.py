"""tactile-arm experiment table1 | damping-sweep | speed-sweep | compare (paper 001)."""

import sys

DESCRIPTIONS = {
    'table1': 'Table I: soft reactive control at 0.1-0.4 rad/s, c = 5, l_f = 0.5 m.',
    'damping-sweep': 'Fig. 6a: the damping c at 0.2 rad/s.',
    'speed-sweep': 'Fig. 6b: the pre-contact speed at c = 5.',
    'compare': 'Fig. 8: soft/stiff link x control stop/reactive control at each speed, with '
               'the UR-like protective stop.',
}


def add_to(experiment_subparsers) -> None:
    """Add the collision experiments to `tactile-arm experiment`."""
    for name, text in DESCRIPTIONS.items():
        p = experiment_subparsers.add_parser(
            name, help=text, description=text + ' A batch run over the same algorithm modules '
            'as the node graph (MuJoCo, TacLink renderer + estimator or tau-observer, the '
            'strategy), much faster than the graph; writes JSON rows, a Markdown report with '
            'the paper\'s numbers and PNG plots.')
        p.add_argument('--trials', type=int, default=5, help='trials per condition (seeds)')
        p.add_argument('--duration', type=float, default=1.6, help='sim seconds per trial')
        p.add_argument('--workers', type=int, default=2, help='parallel worker processes')
        p.add_argument('--json', default='', help='write {"rows": [...]} to FILE')
        p.add_argument('--out', default='', help='directory for the report and plots')
        p.add_argument('--no-progress', action='store_true')
        p.set_defaults(experiment_main=run_collision_experiment, experiment_name=name)


def run_collision_experiment(args) -> int:
    from tactile_arm.experiments.collision import TrialConfig
    from dataclasses import replace
    from tactile_arm.experiments.sweeps import calibrate_stiff_observer, report_markdown, \
        run_sweep, SWEEPS, write_outputs
    if args.trials < 1 or args.duration <= 0 or args.workers < 1:
        print('experiment: --trials, --duration and --workers must be positive', file=sys.stderr)
        return 2
    conditions = SWEEPS[args.experiment_name]()
    base = TrialConfig(duration=args.duration)
    observer = None
    if any(c.link == 'stiff' for c in conditions):
        observer = calibrate_stiff_observer(base)
        base = replace(base, observer_threshold_Nm=observer['observer_threshold_Nm'])
    sweep = run_sweep(conditions, args.trials, base, workers=args.workers,
                      progress=not args.no_progress)
    if observer is not None:
        sweep['observer'] = observer
    print(report_markdown(args.experiment_name, sweep, base))
    write_outputs(args.experiment_name, sweep, conditions, base, args.json or None,
                  args.out or None)
    return 0
