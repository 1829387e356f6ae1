"""The MJCF as the estimator's model: external torques, frames, J_c, joint accelerations."""

import mujoco
import numpy as np
import pytest

from tactile_arm.estimation.acceleration import AccelerationConfig, AccelerationEstimator
from tactile_arm.estimation.arm_model import ArmModel
from tactile_arm.sim.world import ArmWorld, WorldConfig


@pytest.fixture
def world():
    return ArmWorld(WorldConfig(scenario='whole_arm_4dof'))


def _true_contact_torques(world) -> np.ndarray:
    """J_c^T F summed over the contacts on the arm, from the simulator's own state."""
    m, d = world.model, world.data
    tau = np.zeros(world.n)
    jacp = np.zeros((3, m.nv))
    for c in world.contacts():
        mujoco.mj_jac(m, d, jacp, None, c.position, m.geom_bodyid[m.geom(c.arm_geom).id])
        tau += jacp[:, world.dof_adr].T @ c.force
    return tau


def test_external_torques_are_model_minus_drive_torques(world):
    arm = ArmModel(world.model, world.spec.joints, world.spec.patches)
    errors_static, errors_dynamic, tau_seen = [], [], []
    for k in range(1600):
        t = k * 1e-3
        sliding = 0.04 * np.sin(3 * (t - 0.7)) if k > 700 else 0.0
        world.set_probe_target([0.12 + sliding, 0.01, 1.052])   # press, then slide
        if k % 2 == 0 and k > 700:          # and move the arm under the probe
            world.command_velocity([0.2 * np.sin(4 * t), 0.1, 0.0, 0.2])
        world.step()
        if k < 550:                         # the impact's ringing has settled
            continue
        arm.set_state(world.joint_positions(), world.joint_velocities())
        truth = _true_contact_torques(world)
        qacc = world.data.qacc[world.dof_adr]
        errors_dynamic.append(arm.external_torques(world.joint_loads(), qacc) - truth)
        if k < 700:
            errors_static.append(arm.external_torques(world.joint_loads()) - truth)
        tau_seen.append(truth)
    assert np.abs(np.array(tau_seen)[:, 0]).max() > 0.5          # the probe pressed
    assert np.abs(errors_static).max() < 2e-3                    # quasi-static press
    assert np.abs(errors_dynamic).max() < 5e-3                   # with M qdd, moving arm


def test_patch_frames_and_jacobian_agree_with_the_simulator(world):
    arm = ArmModel(world.model, world.spec.joints, world.spec.patches)
    rng = np.random.default_rng(1)
    m, d = world.model, world.data
    for _ in range(10):
        q = rng.uniform(-1.0, 1.0, 4)
        d.qpos[world.qpos_adr] = q
        mujoco.mj_forward(m, d)
        arm.set_state(q, np.zeros(4))
        for patch in world.spec.patches:
            sid = world.patch_site_ids[patch]
            pos, rot = arm.patch_frame(patch)
            np.testing.assert_allclose(pos, d.site_xpos[sid], atol=1e-12)
            np.testing.assert_allclose(rot, d.site_xmat[sid].reshape(3, 3), atol=1e-12)
            point = arm.patch_to_world(patch, [[0.01, 0.1, 0.05]])[0]
            jac = arm.contact_jacobian(patch, point)
            # J_c by finite differences of the point fixed to the link
            local = (point - pos) @ rot
            numeric = np.zeros((3, 4))
            for j in range(4):
                dq = np.zeros(4)
                dq[j] = 1e-6
                arm.set_state(q + dq, np.zeros(4))
                numeric[:, j] = (arm.patch_to_world(patch, [local])[0] - point) / 1e-6
            arm.set_state(q, np.zeros(4))
            np.testing.assert_allclose(jac, numeric, atol=1e-5)


def test_unknown_joint_is_refused(world):
    with pytest.raises(ValueError, match='no joint'):
        ArmModel(world.model, ('shoulder_pitch', 'wrist'))


def test_acceleration_estimator():
    raw = AccelerationEstimator(2, AccelerationConfig())
    assert np.all(raw.update(0.0, [0.0, 1.0]) == 0.0)
    np.testing.assert_allclose(raw.update(0.001, [0.002, 1.0]), [2.0, 0.0])
    np.testing.assert_allclose(raw.update(0.001, [5.0, 5.0]), [2.0, 0.0])   # repeated stamp
    assert np.all(raw.update(1.0, [0.0, 0.0]) == 0.0)                     # a gap restarts
    filtered = AccelerationEstimator(1, AccelerationConfig(time_constant_s=0.009))
    filtered.update(0.0, [0.0])
    filtered.update(0.001, [0.001])                                        # first: raw, 1.0
    assert filtered.update(0.002, [0.001])[0] == pytest.approx(0.9)         # 1 + 0.1 (0 - 1)
    off = AccelerationEstimator(1, AccelerationConfig(enabled=False))
    off.update(0.0, [0.0])
    assert off.update(0.001, [1.0])[0] == 0.0 and not off.enabled
