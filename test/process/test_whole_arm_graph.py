"""The whole-arm collision trial (papers 000 + 001) through the node graph agrees with the batch.

The graph: ``tactile-arm launch whole_arm_collision teleop:=true`` (arm_driver with the
``whole_arm_4dof_obstacle`` post, taxel_skin, torque_sensors, force_estimator on the taxel
path, admittance_controller with ``config/admittance_controller_whole_arm.yaml``, teleop; six
processes over Fast DDS), the driver at real-time factor 0.1 so that they keep up on two cores
(every node runs in sim time): at 0.25x, on a slow hour of the CI machine, the commands came late
enough in sim time that the peak force was 3.72 N against the batch's 2.65 N. The driver starts
at the batch's start pose of the same seed (``start_positions``: J1 0.02 rad plus the seeded
shift before the touch); teleop holds still
until the observer sees every stream, then its ``profile_file`` is set to the upper-arm
condition (J1 at 0.2 rad/s into the post). The batch:
``tactile_arm.experiments.whole_arm_collision.run_whole_arm_trial``, the same modules in one
process, seeds 0-4. Both are measured by ``collision_metrics`` on the force on the post
(``/ground_truth/gauge_wrench``; the batch: ``ArmWorld.gauge_force``) with the controller's
engaged modes.

Checked: the estimator detects the contact (|/contact/wrench| reaches eps_c), the controller
goes reactive, the arm backs off (the commanded and the actual J1 velocity reverse sign), no
protective stop, and the peak force stays below the force at which the ``none`` strategy's
batch trial ended in a protective stop. Tolerances against the batch means:

- reactive time within 12 ms: one 10 ms skin frame (the graph's operator starts at an
  arbitrary phase of the driver's 100 Hz skin frames, so the touch falls anywhere in a frame;
  the batch's seeds shift the start by up to one frame of travel) plus one 2 ms controller
  period (the graph's DDS hops, about 0.5 ms wall each, are 0.05 ms of sim time at 0.1x,
  but a message can miss a 500 Hz control step);
- peak force within 20 %: across the batch's seeds it grows with the reactive time by about
  0.03 N/ms (2.55 N at 4 ms, 2.74 N at 10 ms), so 12 ms more is about 14 % of 2.65 N;
- recovery time within 20 ms: set by the admittance (M/C = 30 ms) and the arm's deceleration,
  138-142 ms across the batch's seeds; two skin frames for where in a frame the contact ends.
"""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.process

SEEDS = range(5)
REACTIVE_TOL_MS = 12.0
PEAK_TOL = 0.20
RECOVERY_TOL_MS = 20.0


def test_whole_arm_upper_arm_0p2_graph_backs_off_and_agrees_with_batch(ros_env):
    from tactile_arm.experiments.whole_arm_collision import (
        load_controller_values, run_whole_arm_trial, trial_start_positions,
        WholeArmTrialConfig)
    from tactile_arm.orchestration.graph_trial import run_whole_arm_graph_trial, WholeArmGraphConfig

    base = WholeArmTrialConfig(contact_link='upper_arm', speed=0.2, strategy='reactive')
    q0 = trial_start_positions(base)                     # seed 0's start pose
    graph = run_whole_arm_graph_trial(WholeArmGraphConfig(
        contact_link='upper_arm', speed=0.2, start_positions=tuple(float(v) for v in q0),
        real_time_factor=0.1, sim_duration=0.8))
    g, log = graph.metrics, graph.launch_log[-3000:]
    assert g.collided and g.reacted and g.recovered, (g.reason, log)
    assert graph.counts['protective_stop'] == 0, log
    # no fail-safe (estimate silent while moving) from the operator's start to the release;
    # when the launcher stops the graph, the estimator may exit before the controller: a trip
    # then is not part of the trial
    trips = [(t, m) for t, m in graph.modes
             if m == 'fail_safe' and graph.t[0] <= t <= g.recovery_end_time]
    assert not trips, (trips, [line for line in graph.launch_log.splitlines()
                               if 'fail-safe: ' in line])
    # the taxel + torque estimate saw the contact and the controller went reactive on it
    eps_c = load_controller_values()['eps_c']
    assert np.nanmax(graph.estimated_force) >= eps_c, log
    assert 'reactive' in [m for _, m in graph.modes], (graph.modes, log)
    # before the reaction the operator's +0.2 rad/s passed; after it, J1 is driven back
    before = graph.commanded_velocity[graph.t < g.reaction_start_time]
    after = graph.commanded_velocity[graph.t >= g.reaction_start_time]
    assert np.isclose(before[-1], 0.2), before[-5:]
    assert after.min() < -0.05, after.min()
    moved = graph.actual_velocity[graph.joint_t >= g.reaction_start_time]
    assert moved.min() < -0.05, moved.min()

    batch = [run_whole_arm_trial(WholeArmTrialConfig(contact_link='upper_arm', speed=0.2,
                                                     seed=s)) for s in SEEDS]
    assert all(b.metrics.collided and b.metrics.reacted and b.metrics.recovered
               and not b.protective_stop for b in batch)
    none = run_whole_arm_trial(WholeArmTrialConfig(contact_link='upper_arm', speed=0.2,
                                                   strategy='none', seed=0))
    assert none.protective_stop
    b_react = np.mean([b.metrics.reactive_time for b in batch]) * 1e3
    b_peak = np.mean([b.metrics.peak_impact_force for b in batch])
    b_rec = np.mean([b.metrics.recovery_time for b in batch]) * 1e3
    g_react, g_rec = g.reactive_time * 1e3, g.recovery_time * 1e3
    summary = (f'graph: reactive {g_react:.1f} ms, peak {g.peak_impact_force:.3f} N, recovery '
               f'{g_rec:.0f} ms, J1 command min {after.min():.3f} rad/s, fail-safe trips (whole '
               f'run) {graph.counts["fail_safe_trips"]}, wall '
               f'{graph.wall_s:.1f} s; batch (seeds 0-4): {b_react:.1f} ms, {b_peak:.3f} N, '
               f'{b_rec:.1f} ms; none: {none.metrics.peak_impact_force:.1f} N at its '
               f'protective stop')
    print(summary)
    assert g.peak_impact_force < none.metrics.peak_impact_force, summary
    assert abs(g_react - b_react) <= REACTIVE_TOL_MS, summary
    assert abs(g.peak_impact_force - b_peak) <= PEAK_TOL * b_peak, summary
    assert math.isfinite(g_rec) and abs(g_rec - b_rec) <= RECOVERY_TOL_MS, summary



def test_whole_arm_stop_strategy_stays_stopped_in_the_graph(procs):
    """As a user runs it: ``launch whole_arm_collision teleop:=true
    strategy:=stop`` at 1.0x. The stop halts J1 on the post and the controller's mode stays
    ``stopped`` (latched, zero velocity) while the operator still pushes and the taxel estimate,
    late now and then on two loaded cores, comes and goes at rest. Before the fix it alternated
    stopped/hold (three times in 30 s of `topic echo`)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from conftest import tactile_arm_cmd
    from ros_probe import GraphProbe

    launch = procs.start(tactile_arm_cmd() + ['launch', 'whole_arm_collision', 'teleop:=true',
                                              'strategy:=stop', '--color', 'never'],
                         name='launch')
    history = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with GraphProbe() as probe:
        modes, commands = [], []
        probe.node.create_subscription(String, '/admittance_controller/mode',
                                       lambda m: modes.append(m.data), history)
        probe.node.create_subscription(
            JointState, '/admittance_controller/commanded_velocity',
            lambda m: commands.append((len(modes), list(m.velocity))), 100)
        assert probe.spin_until(lambda: 'stopped' in modes, 120.0), \
            (modes, procs.log(launch)[-3000:])
        at = modes.index('stopped')
        probe.spin_for(10.0)               # the window watched: the operator pushes on
        after = modes[at:]
        # the fail-safe may trip while J1 still coasts to rest (a silent estimate while
        # moving: zero as well); a hold at rest is what alternated
        assert 'hold' not in after and set(after) <= {'stopped', 'fail_safe'} \
            and after[-1] == 'stopped', (after, procs.log(launch)[-3000:])
        late = [v for n, v in commands if n > at]
        assert late and not any(any(v) for v in late[50:]), late[-5:]
    assert launch.poll() is None, procs.log(launch)[-3000:]
