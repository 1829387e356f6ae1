"""The batch chain (sim + skin + torque sensors + estimator) on a short probe trace (Fig. 4)."""

import json

import numpy as np
import pytest

from tactile_arm.cli.experiment import run_probe_trace
from tactile_arm.cli.main import main as cli_main
from tactile_arm.experiments.probe_trace import default_plan, ProbePlanner
from tactile_arm.experiments.whole_arm_pipeline import WholeArmPipeline

pytestmark = pytest.mark.slow


def test_short_trace_meets_the_targets_and_writes_json_and_plot(tmp_path):
    out, plot = tmp_path / 'trace.json', tmp_path / 'fig4.png'
    code = cli_main(['experiment', 'probe-trace', '--upper-s', '4', '--forearm-s', '3',
                     '--json', str(out), '--plot', str(plot)])
    assert code == 0
    figures = json.loads(out.read_text())
    for key, bound in (('contact_point_error_mm', 5.0), ('force_magnitude_error_pct', 5.0),
                       ('force_direction_error_deg', 5.0)):
        assert set(figures[key]) >= {'mean', 'p95'}
        assert figures[key]['mean'] <= bound, (key, figures[key])
        for patch in ('upper_arm', 'forearm'):
            assert figures['per_patch'][patch][key]['mean'] <= bound, (patch, key)
    frames = figures['frames']
    assert frames['pressed'] > 300 and frames['missed'] == 0 and frames['false_contacts'] == 0
    assert figures['per_patch']['upper_arm']['axial_share_of_true_force_pct']['mean'] > 10.0
    assert plot.stat().st_size > 50_000


def test_without_the_skin_fill_friction_along_the_upper_arm_is_lost():
    _, figures = run_probe_trace(upper_s=3.0, forearm_s=1.0, unobservable='link_axis')
    upper = figures['per_patch']['upper_arm']
    assert upper['force_direction_error_deg']['mean'] > 8.0          # the axial friction
    assert upper['across_link_direction_error_deg']['mean'] < 5.0


def test_the_probe_plan_presses_where_it_says():
    pipeline = WholeArmPipeline()
    planner = ProbePlanner(pipeline, default_plan())
    world = pipeline.world
    k_trace = planner.plan.index(next(p for p in planner.plan if p.name == 'trace upper arm'))
    t_check = planner.starts[k_trace] + 0.125 * planner.plan[k_trace].duration_s
    for _ in range(int(round(t_check / 1e-3))):
        world.set_probe_target(planner.target(world.time)[0])
        world.step()
    pose = planner.plan[k_trace].pose(0.125)
    assert pose.force_N == pytest.approx(6.0)
    force, point = world.contact_summary()
    assert np.linalg.norm(force) == pytest.approx(pose.force_N, rel=0.15)
    expected = planner.world_target(type(pose)(pose.patch, pose.x_mm, pose.y_mm, 0.0, -0.01))
    assert np.linalg.norm(point - expected) < 0.01          # within a probe radius
