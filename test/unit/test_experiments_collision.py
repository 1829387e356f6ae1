"""The batch collision pipeline (paper 001, Sec. IV-B/C) on short trials."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_arm.experiments.collision import run_trial, TrialConfig
from tactile_arm.experiments.sweeps import Condition, condition_row, report_markdown
from tactile_arm.sim.world import ArmWorld, WorldConfig

BASE = TrialConfig(duration=0.9)


def test_reduced_skin_agrees_with_the_full_skin_under_the_fixture():
    full = ArmWorld(WorldConfig(max_contact_force_N=1000.0))
    reduced = ArmWorld(WorldConfig(max_contact_force_N=1000.0, skin_active_region=(3, 13, 5, 18)))
    assert reduced.model.nv < full.model.nv / 2
    for world in (full, reduced):
        for k in range(900):
            if k % 2 == 0:
                world.command_velocity([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
            world.step()
    f_full = np.linalg.norm(full.gauge_force())
    f_red = np.linalg.norm(reduced.gauge_force())
    assert f_full > 0.2
    assert f_red == pytest.approx(f_full, rel=0.05)
    d_full = np.linalg.norm(full.skin_displacements(), axis=1).max()
    d_red = np.linalg.norm(reduced.skin_displacements(), axis=1).max()
    assert d_red == pytest.approx(d_full, abs=0.5e-3)


def test_soft_reactive_trial_detects_reacts_and_reverses():
    result = run_trial(replace(BASE, link='soft', strategy='reactive', speed=0.2))
    m = result.metrics
    assert m.collided and m.reacted
    assert 0.0 < m.reactive_time < 0.2
    assert 0.2 < m.peak_impact_force < 5.0
    assert result.commanded_velocity.min() < 0.0      # the reactive law reverses joint 1
    assert not result.protective_stop


def test_stiff_link_with_the_observer_gives_a_much_larger_peak():
    soft = run_trial(replace(BASE, link='soft', strategy='stop', speed=0.2))
    stiff = run_trial(replace(BASE, link='stiff', strategy='stop', speed=0.2,
                              observer_threshold_Nm=5.0))
    assert stiff.metrics.reacted
    assert stiff.metrics.peak_impact_force > 10.0 * soft.metrics.peak_impact_force
    # control stop holds: the commanded velocity is zero once engaged
    assert np.all(stiff.commanded_velocity[stiff.engaged] == 0.0)


def test_condition_rows_have_the_issue_keys():
    result = run_trial(replace(BASE, link='stiff', strategy='reactive', speed=0.2,
                               observer_threshold_Nm=5.0))
    row = condition_row(Condition('stiff', 'reactive', 0.2), [result, result])
    for key in ('speed_rad_s', 'damping', 'link', 'strategy', 'trials', 'protective_stop',
                'reactive_time_ms', 'recovery_time_ms', 'peak_force_N'):
        assert key in row
    assert row['trials'] == 2
    assert math.isfinite(row['peak_force_N']['mean'])
    text = report_markdown('compare', {'rows': [row], 'timing': {
        'trials': 2, 'sim_s': 1.8, 'wall_s': 1.0, 'real_time_factor': 1.8, 'workers': 1}}, BASE)
    assert '| stiff | reactive | 0.2 |' in text
