"""tactile-arm calibrate: sensor calibrations in simulation (one sub-command per sensor kind).

``tactile-arm calibrate torque-sensors``: the paper's procedure for the optical joint torque
sensors (paper 000, Sec. 2, Fig. 2b): reference weights on a lever arm, best-fit line,
non-linearity in % FS, and (``--degree``, default 5) a polynomial correction; writes the
calibration YAML that the ``torque_sensors`` node loads.

``tactile-arm calibrate taclink`` / ``taclink-train`` (paper 001) come from
``tactile_arm/cli/calibrate_taclink.py``; another sensor's calibration is one more
``register_*`` function in ``SUBCOMMANDS``.
"""

import argparse
import json
import sys
from pathlib import Path
from typing import Callable, List

COMMAND = 'calibrate'
DEFAULT_TORQUE_CALIBRATION = 'config/torque_calibration.yaml'


def register_torque_sensors(csub) -> None:
    t = csub.add_parser(
        'torque-sensors', help='optical joint torque sensors: reference weights on a lever arm',
        description='Calibrate the four optical joint torque sensors of the whole_arm_4dof arm '
        'as the paper does (reference weights hung on a lever arm, best-fit line, non-linearity '
        'in % of the full-scale output span), plus a polynomial correction of the line '
        '(--degree, 1 = the paper\'s line only). Writes the calibration YAML that the '
        'torque_sensors node loads, optionally a Fig. 2b-like plot and a JSON summary.',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    t.add_argument('--out', default=DEFAULT_TORQUE_CALIBRATION,
                   help='calibration YAML to write')
    t.add_argument('--plot', default='', metavar='FILE.png', help='Fig. 2b-like plot')
    t.add_argument('--json', default='', metavar='FILE',
                   help='write {"joints": [{"name", "nonlinearity_pct_fs", "resolution_Nm"}]}')
    t.add_argument('--degree', type=int, default=5,
                   help='polynomial correction degree on the best-fit line (1..9)')
    t.add_argument('--lever-arm', type=float, default=0.25, help='lever arm of the weights (m)')
    t.add_argument('--weights', type=int, default=10, help='reference weights per side')
    t.add_argument('--samples', type=int, default=16, help='readings averaged per load')
    t.add_argument('--seed', type=int, default=0, help='noise seed of the sensors')
    t.set_defaults(calibrate_main=torque_sensors_main)


def register_taclink(csub) -> None:
    """``taclink`` and ``taclink-train`` (paper 001), defined in ``calibrate_taclink``."""
    try:
        from tactile_arm.cli import calibrate_taclink
    except ImportError:          # that part of the package is not installed
        return
    calibrate_taclink.add_to(csub)


# One registrar per calibration kind (``tactile-arm calibrate <kind>``).
SUBCOMMANDS: List[Callable] = [register_torque_sensors, register_taclink]


def register(subparsers) -> None:
    p = subparsers.add_parser('calibrate', help='calibrate a simulated sensor',
                              description='Sensor calibrations in simulation; each writes the '
                              'file its node loads.')
    csub = p.add_subparsers(dest='calibrate_cmd', required=True, metavar='KIND')
    for add in SUBCOMMANDS:
        add(csub)


def main(args) -> int:
    return args.calibrate_main(args)


def calibrate_torque_sensors(degree: int = 5, lever_arm_m: float = 0.25, n_weights: int = 10,
                             samples_per_load: int = 16, seed: int = 0):
    """The procedure on each of the four sensors (joint names of whole_arm_4dof)."""
    from tactile_arm.sim.whole_arm_gen import JOINTS
    from tactile_arm.torque.calibration import calibrate, CalibrationProcedure
    from tactile_arm.torque.optical_sensor import OpticalTorqueSensor, paper_sensor_configs

    procedure = CalibrationProcedure(lever_arm_m=lever_arm_m, n_weights=n_weights,
                                     samples_per_load=samples_per_load,
                                     polynomial_degree=degree)
    return [calibrate(OpticalTorqueSensor(c), procedure)
            for c in paper_sensor_configs(tuple(JOINTS), seed=seed)]


def torque_sensors_main(args) -> int:
    from tactile_arm.torque.calibration import plot_calibration, write_calibration_yaml

    try:
        results = calibrate_torque_sensors(args.degree, args.lever_arm, args.weights,
                                           args.samples, args.seed)
    except ValueError as exc:
        print(f'tactile-arm calibrate torque-sensors: {exc}', file=sys.stderr)
        return 2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_calibration_yaml(out, [r.calibration for r in results])
    print(f'{"joint":16s} {"range N m":>10s} {"gain V/(N m)":>13s} {"NL % FS":>8s} '
          f'{"resolution mN m":>16s}')
    for r in results:
        c = r.calibration
        print(f'{r.name:16s} {c.range_nm:10.2f} {c.gain_v_per_nm:13.4f} '
              f'{c.nonlinearity_pct_fs:8.2f} {1e3 * c.resolution_nm:16.2f}')
    print(f'wrote {out} (polynomial correction degree {args.degree})')
    if args.plot:
        print(f'wrote {plot_calibration(results, args.plot)}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump({'joints': [r.summary() for r in results]}, fh, indent=2)
        print(f'wrote {args.json}')
    return 0
