"""TacLink pieces around the algorithms: camera node config and input check, renderer reuse,
the geometric inverse on a flat-pad plateau and on a spoke its neighbours decide, hysteresis,
the estimator settings file and the estimator-side glue (image decoding, frame pairing, world
frame)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tactile_arm.params import validate
from tactile_arm.taclink.camera import CameraIntrinsics
from tactile_arm.taclink.deformation import single_indentation_depths
from tactile_arm.taclink.estimator import EstimatorConfig, Fault, Status, TacLinkEstimator
from tactile_arm.taclink.estimator_config import (
    build_estimator, contact_in_world, FramePairer, image_from_fields, load_settings,
    save_settings, TacLinkSettings)
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.inverse import InverseConfig
from tactile_arm.taclink.node_config import (
    camera_intrinsics, check_node_cloud, render_config, TACLINK_CAMERA_PARAMS)
from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config'
G = BarrelGeometry()
REST = G.node_rest_positions()
FIELDS = ('x', 'y', 'z', 'dx', 'dy', 'dz')


def _defaults():
    return {s.name: s.default for s in TACLINK_CAMERA_PARAMS}


def _cloud(nodes):
    return np.hstack([nodes, nodes - REST]).astype(np.float32)


# --- taclink_camera: parameters and the input check ---------------------------------------
def test_camera_params_defaults_are_valid_and_build_the_models():
    values = _defaults()
    for spec in TACLINK_CAMERA_PARAMS:
        assert validate(spec, spec.default) is None, spec.name
        assert spec.description
    cam0, cam1 = camera_intrinsics(values, CONFIG)
    assert (cam0.width, cam0.height, cam0.camera_name) == (320, 240, 'taclink_cam0')
    assert cam1.camera_name == 'taclink_cam1'
    assert render_config(values).reuse_tolerance == pytest.approx(5e-5)


def test_camera_calibration_is_scaled_to_the_node_resolution():
    values = dict(_defaults(), width=640, height=480)
    cam0, _ = camera_intrinsics(values, CONFIG)
    shipped = CameraIntrinsics.load_yaml(CONFIG / 'taclink_cam0.yaml')
    assert (cam0.width, cam0.height) == (640, 480)
    assert cam0.fx == pytest.approx(2.0 * shipped.fx)
    with pytest.raises(FileNotFoundError, match='cam1_calibration'):
        camera_intrinsics(dict(_defaults(), cam1_calibration='missing.yaml'), CONFIG)


def test_node_cloud_check_refuses_each_kind_of_bad_input_with_a_reason():
    good = _cloud(REST)
    assert check_node_cloud(FIELDS, good, 'taclink', REST, 0.04) is None
    assert check_node_cloud(FIELDS, good[:100], 'taclink', REST, 0.04)[0] == 'wrong_count'
    assert check_node_cloud(('a', 'b', 'c'), good[:, :3], 'taclink', REST, 0.04)[0] == \
        'wrong_fields'
    assert check_node_cloud(FIELDS, good, 'world', REST, 0.04)[0] == 'wrong_frame'
    bad = good.copy()
    bad[7, 1] = np.nan
    key, reason = check_node_cloud(FIELDS, bad, 'taclink', REST, 0.04)
    assert key == 'non_finite' and '1 nodes' in reason
    far = good.copy()
    far[3, :3] += 0.1
    assert check_node_cloud(FIELDS, far, 'taclink', REST, 0.04)[0] == 'implausible'


# --- the renderer's reuse of drawn markers ------------------------------------------------
def test_reuse_matches_the_full_redraw_and_skips_a_static_skin():
    full = TacLinkRenderer(G, config=RenderConfig(seed=3))
    reuse = TacLinkRenderer(G, config=RenderConfig(seed=3, reuse_tolerance=1e-9))
    for depth in (0.0, 0.004, 0.008, 0.012, 0.012, 0.006, 0.0):
        nodes = REST - single_indentation_depths(G, 0.13, 2.8, depth)[:, None] \
            * G.radial_directions()
        a, b = full.render_nodes(nodes), reuse.render_nodes(nodes)
        for x, y in zip(a, b):
            assert np.abs(x.astype(int) - y).max() <= 1
    first = reuse.render_nodes(REST)
    second = reuse.render_nodes(REST)
    assert all(r.last_restamped == 0 for r in reuse.renderers)    # unchanged: nothing drawn
    assert not np.array_equal(first[0], second[0])                  # the noise is new


# --- the geometric inverse: two rings pressed alike (a flat pad between two rings) --------
def test_inverse_keeps_a_two_ring_plateau_deep():
    renderer = TacLinkRenderer(G, config=RenderConfig(seed=1))
    estimator = TacLinkEstimator(G)
    errors = []
    for phi in (2.6, 2.7, 2.8, 3.0):
        for depth in (0.011, 0.012, 0.013):
            truth = single_indentation_depths(G, 0.13, phi, depth, spread_radius=0.05)
            out = estimator.estimate(renderer.render_depths(truth), check_frozen=False)
            errors.append(out.contact_depth - truth.max())
    assert np.max(np.abs(errors)) < 1e-3


# The gauge pad's imprint at the calibration's toward_cam1 region, 23 mm (the sim's nodal
# depths, 0.1 mm; spokes 6-15, rings 0-15; every other spoke at rest).
_PAD_AT_TOWARD_CAM1 = [
    [0, 0, 0, 0, 1, 2, 3, 4, 6, 9, 10, 10, 9, 7, 5, 4],
    [0, 0, 0, 1, 1, 2, 4, 7, 12, 17, 21, 21, 17, 12, 8, 7],
    [0, 0, 0, 1, 2, 3, 7, 12, 20, 32, 44, 44, 32, 21, 13, 10],
    [0, 0, 0, 1, 2, 5, 9, 18, 33, 60, 96, 94, 58, 33, 19, 13],
    [0, 0, 0, 1, 3, 6, 11, 23, 48, 101, 223, 212, 97, 47, 25, 17],
    [0, 0, 0, 1, 3, 6, 12, 25, 52, 109, 228, 217, 104, 51, 27, 17],
    [0, 0, 0, 1, 2, 5, 11, 22, 46, 96, 215, 204, 92, 45, 24, 16],
    [0, 0, 0, 1, 2, 4, 8, 16, 30, 51, 73, 63, 48, 29, 17, 12],
    [0, 0, 0, 1, 2, 3, 6, 10, 17, 26, 33, 31, 25, 17, 11, 9],
    [0, 0, 0, 0, 1, 2, 4, 6, 10, 13, 16, 16, 13, 10, 7, 6]]


def test_inverse_decides_a_near_tied_spoke_by_its_neighbours():
    # On spoke 12, cam0's ring-9 marker is rendered too faint to be found; cam1's last blob
    # is ring 10 at 21.4 mm or ring 6 at rest, near-tied on the spoke's own evidence. Alone,
    # the shallow reading wins (ring 9 at 0 mm for 9.6 mm, ring 10 filled at 12 mm for
    # 21.5 mm); spoke 11 reads ring 10 at 22.8 mm, and with it the deep reading does.
    truth = np.zeros((G.n_rings, G.n_per_ring))
    truth[:, 6:16] = 1e-4 * np.array(_PAD_AT_TOWARD_CAM1).T
    images = TacLinkRenderer(G, config=RenderConfig(seed=0)).render_depths(truth.ravel())

    def spoke_errors(neighbour_per_mm):
        config = dataclasses.replace(EstimatorConfig(),
                                     inverse=InverseConfig(neighbour_per_mm=neighbour_per_mm))
        out = TacLinkEstimator(G, config=config).estimate(images, check_frozen=False)
        return np.abs(out.nodal_depths.reshape(truth.shape) - truth).max(axis=0)

    alone = spoke_errors(0.0)
    assert alone.argmax() == 12 and alone[12] > 5e-3
    decided = spoke_errors(InverseConfig().neighbour_per_mm)
    assert decided[12] < 1e-3 and decided.max() < 1.5e-3


# --- hysteresis ---------------------------------------------------------------------------
def test_hysteresis_holds_a_contact_down_to_the_release_threshold():
    settings = TacLinkSettings(contact_on_threshold_m=0.005, contact_off_threshold_m=0.002)
    estimator = TacLinkEstimator(G, config=settings.estimator_config())

    z, spoke = G.ring_z()[7], G.node_phi()[4]       # on a node: its depth is the press's

    def press(depth, phi=spoke):
        return single_indentation_depths(G, z, phi, depth)

    def frame(depth):
        return estimator.from_depths(press(depth), hysteresis=True)

    assert frame(0.004).status is Status.NO_CONTACT          # loading: not yet
    assert frame(0.0055).status is Status.CONTACT            # from the on threshold
    held = frame(0.003)
    assert held.status is Status.CONTACT and held.force == pytest.approx(
        settings.alpha_f_N_per_m * 0.003, rel=1e-6)          # Eq. 5 on the held contact
    both = estimator.from_depths(np.maximum(press(0.003), press(0.003, spoke + np.pi)),
                                 hysteresis=True)
    assert len(both.contacts) == 1                           # a new shallow region is not held
    assert frame(0.0015).status is Status.NO_CONTACT         # released below 2 mm
    assert frame(0.003).status is Status.NO_CONTACT          # loading again needs 5 mm
    stateless = TacLinkEstimator(G, config=settings.estimator_config())
    stateless.from_depths(press(0.006), hysteresis=True)
    assert stateless.from_depths(press(0.003)).contacts == ()      # no state without it
    stateless.reset()
    assert not stateless.holding


# --- the settings file and the estimator glue ---------------------------------------------
def test_settings_round_trip_validate_and_build_the_estimator(tmp_path):
    shipped = load_settings(CONFIG / 'taclink_estimator.yaml')
    assert shipped.contact_on_threshold_m == pytest.approx(0.005)
    path = save_settings(tmp_path / 'taclink_estimator.yaml',
                         TacLinkSettings(alpha_f_N_per_m=50.0, contact_off_threshold_m=0.003,
                                         calibration={'date': 'today'}), header='test')
    loaded = load_settings(path)
    assert loaded.alpha_f_N_per_m == 50.0 and loaded.calibration == {'date': 'today'}
    assert loaded.contact_force_threshold_N == pytest.approx(0.25)
    estimator = build_estimator(loaded, CONFIG)
    assert estimator.release_threshold == pytest.approx(0.003)
    assert estimator.contacts.config.alpha_f == 50.0
    with pytest.raises(ValueError, match='contact_off_threshold_m'):
        TacLinkSettings(contact_off_threshold_m=0.006)
    with pytest.raises(ValueError, match='unknown keys'):
        TacLinkSettings.from_dict({'alpha_f': 54.3})
    with pytest.raises(ValueError, match='must be a number'):
        TacLinkSettings.from_dict({'alpha_f_N_per_m': 'stiff'})


def test_image_fields_decode_or_give_a_fault():
    data = bytes(range(256)) * 300
    image, fault = image_from_fields(240, 320, 'mono8', 320, data, (320, 240))
    assert fault is None and image.shape == (240, 320) and image[0, 5] == 5
    assert image_from_fields(240, 320, 'rgb8', 960, data * 3, (320, 240))[1][0] is \
        Fault.WRONG_ENCODING
    assert image_from_fields(120, 160, 'mono8', 160, data[:19200], (320, 240))[1][0] is \
        Fault.WRONG_SIZE
    assert image_from_fields(240, 320, 'mono8', 321, data, (320, 240))[1][0] is Fault.WRONG_SIZE


def test_frame_pairer_pairs_by_stamp_and_drops_the_unpaired():
    pairer = FramePairer(max_pending=2)
    assert pairer.add(0, 10, 'a0') is None
    assert pairer.add(1, 10, 'a1') == (10, 'a0', 'a1')
    assert pairer.add(1, 20, 'b1') is None
    assert pairer.add(0, 30, 'c0') is None
    assert pairer.add(1, 30, 'c1') == (30, 'c0', 'c1')
    assert pairer.dropped == 1                               # b1 never found its partner
    assert pairer.add(0, 30, 'again') is None and pairer.dropped == 2
    assert pairer.add(0, 5, 'reset0') is None and pairer.resets == 1
    assert pairer.add(1, 5, 'reset1') == (5, 'reset0', 'reset1')


def test_contact_in_world_rotates_point_and_force():
    estimator = TacLinkEstimator(G)
    contact = estimator.from_depths(single_indentation_depths(G, 0.13, 0.0, 0.01)).contacts[0]
    rot = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # the start pose
    point, force = contact_in_world(contact, rot, np.array([-0.48, -0.13, 0.45]))
    np.testing.assert_allclose(point, rot @ contact.location + [-0.48, -0.13, 0.45])
    assert np.linalg.norm(force) == pytest.approx(contact.force)
    assert force[1] < 0.0          # inward at azimuth 0 (link +x = world +y)
