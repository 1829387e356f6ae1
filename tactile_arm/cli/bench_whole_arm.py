"""tactile-arm bench estimator: the taxel path's cost per update and its accuracy (paper 000).

Accuracy: a short probe trace (``experiment probe-trace`` with shorter phases), its errors
against the ground truth. Cost: ``TaxelContactEstimator.update`` (watershed + Eq. 1 on both
patches, kinematics, model torques, J_c, the force solve) replayed on the trace's contact
frames, the process pinned to one core.
"""

import json
import os
import time
from typing import Any, Dict

COST_TARGET_MS = 1.0


def register_bench(bsub) -> None:
    b = bsub.add_parser('estimator', help='force estimator (taxel path): cost per update, '
                        'accuracy on a probe trace',
                        description='Runs a short probe trace (errors against the ground '
                        'truth, as `experiment probe-trace`), then times the taxel-path '
                        'estimator update (watershed, Eq. 1, kinematics, model torques, J_c, '
                        'force solve) on its contact frames, on one core.')
    b.add_argument('--updates', type=int, default=3000, help='timed updates')
    b.add_argument('--upper-s', type=float, default=6.0, help='trace seconds, upper arm')
    b.add_argument('--forearm-s', type=float, default=5.0, help='trace seconds, forearm')
    b.add_argument('--json', default='', help='write the figures to FILE')
    b.set_defaults(bench_main=bench_estimator)


def _pin_to_one_core() -> int:
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return cpu
    except (AttributeError, OSError):
        return -1


def estimator_cost(estimator, inputs, updates: int) -> Dict[str, Any]:
    """Time ``updates`` calls of ``estimator.update`` cycling over ``inputs``."""
    import numpy as np

    samples = []
    for i in range(updates):
        images, q, qd, tau = inputs[i % len(inputs)]
        start = time.perf_counter()
        estimator.update(images, q, qd, tau)
        samples.append(time.perf_counter() - start)
    ms = 1e3 * np.asarray(samples)
    return {'updates': updates, 'frames': len(inputs), 'mean_ms': float(ms.mean()),
            'p50_ms': float(np.median(ms)), 'p95_ms': float(np.percentile(ms, 95)),
            'p99_ms': float(np.percentile(ms, 99)), 'max_ms': float(ms.max())}


def bench_estimator(args) -> int:
    from tactile_arm.cli.experiment import print_figures, run_probe_trace
    from tactile_arm.estimation.arm_model import ArmModel
    from tactile_arm.estimation.taxel_path import TaxelContactEstimator
    from tactile_arm.experiments.whole_arm_pipeline import PipelineConfig, SCENARIO
    from tactile_arm.sim.world import SCENARIOS

    cpu = _pin_to_one_core()
    record, figures = run_probe_trace(args.upper_s, args.forearm_s, keep_inputs=True)
    print_figures(figures)
    spec = SCENARIOS[SCENARIO]
    estimator = TaxelContactEstimator(ArmModel.from_name(SCENARIO, spec.joints, spec.patches),
                                      PipelineConfig().estimator)
    contact_inputs = [x for x, hit in zip(record.inputs, record.in_contact) if hit]
    cost = estimator_cost(estimator, contact_inputs or record.inputs, args.updates)
    cost.update(core=cpu, target_ms=COST_TARGET_MS, met=bool(cost['mean_ms'] <= COST_TARGET_MS))
    print(f'estimator cost per update on core {cpu} ({cost["updates"]} updates over '
          f'{cost["frames"]} contact frames): mean {cost["mean_ms"]:.3f} ms, p50 '
          f'{cost["p50_ms"]:.3f} ms, p95 {cost["p95_ms"]:.3f} ms, p99 {cost["p99_ms"]:.3f} ms, '
          f'max {cost["max_ms"]:.2f} ms; target mean <= {COST_TARGET_MS:g} ms: '
          f'{"met" if cost["met"] else "MISSED"}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump({'cost': cost, 'trace': figures}, fh, indent=2)
        print(f'wrote {args.json}')
    return 0
