"""The taxel path: regions -> contact point on the link -> force from J_c^T F = tau_ext."""

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tactile_arm.estimation.arm_model import ArmModel
from tactile_arm.estimation.node_config import (
    check_values, FORCE_ESTIMATOR_PARAMS, sources, taxel_path_config)
from tactile_arm.estimation.taxel_path import TaxelContactEstimator, TaxelPathConfig
from tactile_arm.skin.surface import CylinderPatch, PatchSkin
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

ROOT = Path(__file__).resolve().parents[2]
JOINTS = ('shoulder_pitch', 'shoulder_roll', 'upper_arm_yaw', 'elbow')
PATCHES = ('upper_arm', 'forearm')
NOISELESS = TaxelArrayConfig(noise_std_counts=0.0)


@pytest.fixture(scope='module')
def arm():
    model = mujoco.MjModel.from_xml_path(str(ROOT / 'models' / 'whole_arm_4dof.xml'))
    return ArmModel(model, JOINTS, PATCHES)


def _scene(arm, q, contacts):
    """Noise-free images and drive torques for contacts ``[(patch, x_mm, y_mm, F_world)]``."""
    arm.set_state(q, np.zeros(4))
    images, truth = {}, []
    tau_contact = np.zeros(4)
    for patch in PATCHES:
        geometry = CylinderPatch.for_array(patch, arm.placements[patch].radius_m)
        skin = PatchSkin(geometry, TaxelArray(NOISELESS))
        pts, forces = [], []
        _, rot = arm.patch_frame(patch)
        for p, x_mm, y_mm, force in contacts:
            if p != patch:
                continue
            local = geometry.to_frame([[x_mm, y_mm]])[0]
            world = arm.patch_to_world(patch, [local])[0]
            tau_contact += arm.contact_jacobian(patch, world).T @ force      # J_c^T F
            pts.append(local)
            forces.append(rot.T @ force)
            truth.append(world)
        images[patch] = skin.image(np.array(pts).reshape(-1, 3), np.array(forces).reshape(-1, 3))
    tau_drive = arm.model_torques() - tau_contact        # what the torque sensors read
    return images, tau_drive, truth


def _inward(arm, patch, x_mm, y_mm):
    geometry = CylinderPatch.for_array(patch, arm.placements[patch].radius_m)
    _, rot = arm.patch_frame(patch)
    return -(rot @ geometry.outward_normal([[x_mm, y_mm]])[0]), rot[:, 1]


@pytest.mark.parametrize('q', [(np.pi / 2, 0.0, 0.0, 0.0), (1.2, 0.3, -0.4, 0.7)])
def test_forearm_force_is_fully_observable(arm, q):
    q = np.array(q)
    arm.set_state(q, np.zeros(4))
    inward, axis = _inward(arm, 'forearm', 55.0, 120.0)
    force = 5.0 * inward + 1.5 * axis                    # pressing, with friction along
    images, tau, truth = _scene(arm, q, [('forearm', 55.0, 120.0, force)])
    estimate = TaxelContactEstimator(arm, TaxelPathConfig(taxels=NOISELESS)).update(
        images, q, np.zeros(4), tau)
    assert estimate.in_contact and estimate.contact.patch == 'forearm'
    assert estimate.solve.rank == 3
    assert np.linalg.norm(estimate.contact.point_world - truth[0]) < 1e-3
    np.testing.assert_allclose(estimate.force_world, force, atol=0.02 * np.linalg.norm(force))
    assert estimate.contact.normal_force_N == pytest.approx(5.0, rel=0.01)


def test_upper_arm_unobservable_direction_and_its_fills(arm):
    q = np.array([np.pi / 2, 0.1, 0.0, 0.0])
    arm.set_state(q, np.zeros(4))
    inward, axis = _inward(arm, 'upper_arm', 70.0, 100.0)
    force = 6.0 * inward + 2.0 * axis                    # friction along the upper arm
    images, tau, truth = _scene(arm, q, [('upper_arm', 70.0, 100.0, force)])
    results = {}
    for fill in ('skin_normal', 'link_axis', 'none'):
        config = TaxelPathConfig(taxels=NOISELESS, unobservable=fill)
        results[fill] = TaxelContactEstimator(arm, config).update(images, q, np.zeros(4), tau)
    solve = results['none'].solve
    assert solve.rank == 2
    # The joints cannot feel a force along the line from the shoulder through the point.
    shoulder = arm.data.xpos[arm.model.body('shoulder').id]
    line = truth[0] - shoulder
    line /= np.linalg.norm(line)
    assert abs(solve.unobservable_basis[:, 0] @ line) == pytest.approx(1.0, abs=2e-3)
    # none: the observable projection; link_axis: no axial force; skin_normal: all of it.
    observable = force - line * (line @ force)
    np.testing.assert_allclose(results['none'].force_world, observable, atol=0.05)
    assert abs(results['link_axis'].force_world @ axis) < 1e-9
    np.testing.assert_allclose(results['skin_normal'].force_world, force, atol=0.1)


def test_link_axis_fill_is_exact_for_a_frictionless_contact(arm):
    q = np.array([np.pi / 2, -0.2, 0.0, 0.3])
    arm.set_state(q, np.zeros(4))
    inward, _ = _inward(arm, 'upper_arm', 50.0, 150.0)
    images, tau, _ = _scene(arm, q, [('upper_arm', 50.0, 150.0, 4.0 * inward)])
    config = TaxelPathConfig(taxels=NOISELESS, unobservable='link_axis')
    estimate = TaxelContactEstimator(arm, config).update(images, q, np.zeros(4), tau)
    np.testing.assert_allclose(estimate.force_world, 4.0 * inward, atol=0.04)


def test_several_regions_and_no_contact(arm):
    q = np.array([np.pi / 2, 0.0, 0.0, 0.0])
    arm.set_state(q, np.zeros(4))
    strong, _ = _inward(arm, 'forearm', 64.5, 150.0)
    weak, _ = _inward(arm, 'upper_arm', 64.5, 60.0)
    images, tau, truth = _scene(arm, q, [('forearm', 64.5, 150.0, 5.0 * strong),
                                         ('upper_arm', 64.5, 60.0, 2.0 * weak)])
    estimator = TaxelContactEstimator(arm, TaxelPathConfig(taxels=NOISELESS))
    estimate = estimator.update(images, q, np.zeros(4), tau)
    assert sorted(r.patch for r in estimate.regions) == ['forearm', 'upper_arm']
    assert estimate.contact.patch == 'forearm'
    assert estimate.labels['upper_arm'].max() == 1
    empty = {p: np.zeros((10, 6), dtype=np.uint16) for p in PATCHES}
    none = estimator.update(empty, q, np.zeros(4), arm.model_torques())
    assert not none.in_contact and np.all(none.force_world == 0.0) and not none.regions


def test_node_config_builds_the_path_config():
    values = {s.name: s.default for s in FORCE_ESTIMATOR_PARAMS}
    config = taxel_path_config(values)
    assert config.taxels == dataclasses.replace(TaxelArrayConfig(), noise_std_counts=0.0)
    assert config.unobservable == 'skin_normal' and config.min_region_sum == 100.0
    assert sources(values) == ('taxel',)
    with pytest.raises(ValueError, match='unknown'):
        sources({**values, 'sources': 'taxel,sonar'})
    with pytest.raises(ValueError, match='min_peak_intensity'):
        taxel_path_config({**values, 'taxel_min_peak_intensity': 5.0})
    with pytest.raises(ValueError, match='unobservable'):
        TaxelPathConfig(unobservable='guess')
    assert check_values(values) is None
    assert 'min_peak_intensity' in check_values({**values, 'taxel_min_peak_intensity': 5.0})
    assert 'duplicate' in check_values({**values, 'taxel_patches': 'forearm,forearm'})
