"""TacLink camera model: fisheye projection, back-projection, calibration YAML."""

import cv2
import numpy as np
import pytest
import yaml

from tactile_arm.taclink.camera import CameraIntrinsics, default_intrinsics, taclink_cameras
from tactile_arm.taclink.geometry import BarrelGeometry


@pytest.fixture(scope='module')
def cameras():
    return taclink_cameras(BarrelGeometry())


def test_cameras_sit_on_the_axis_at_both_ends(cameras):
    g = BarrelGeometry()
    cam0, cam1 = cameras
    np.testing.assert_allclose(cam0.position, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(cam1.position, [0.0, 0.0, g.length])
    np.testing.assert_allclose(cam0.axis, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(cam1.axis, [0.0, 0.0, -1.0])


def test_rest_markers_of_the_field_project_inside_the_image(cameras):
    g = BarrelGeometry()
    markers = g.marker_rest_positions()
    for cam in cameras:
        near = (markers - cam.position) @ cam.axis <= 0.6 * g.length
        _, inside = cam.project(markers[near])
        assert inside.all()


def test_project_then_back_project_gives_the_ray(cameras):
    rng = np.random.default_rng(0)
    g = BarrelGeometry()
    for cam in cameras:
        points = g.marker_rest_positions()[rng.choice(g.n_nodes, 100, replace=False)]
        pixels, _ = cam.project(points)
        rays = cam.back_project_link(pixels)
        expected = points - cam.position
        expected /= np.linalg.norm(expected, axis=1, keepdims=True)
        assert np.max(np.linalg.norm(rays - expected, axis=1)) < 1e-9


def test_back_project_then_project_gives_the_pixel(cameras):
    rng = np.random.default_rng(1)
    cam = cameras[1]
    k = cam.intrinsics
    radius = np.sqrt(rng.uniform(0.0, 1.0, 500)) * 115.0
    angle = rng.uniform(-np.pi, np.pi, 500)
    pixels = np.column_stack([k.cx + radius * np.cos(angle), k.cy + radius * np.sin(angle)])
    rays = cam.back_project(pixels)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-12)
    again, _ = cam.project_camera_frame(rays * 0.1)
    assert np.max(np.abs(again - pixels)) < 1e-6
    # Past the rim of the lens's image circle there is no ray.
    corner = cam.back_project(np.array([[0.0, 0.0]]))
    assert np.isnan(corner).all() and k.theta_max < np.pi


def test_projection_matches_opencv_fisheye(cameras):
    cam = cameras[0]
    k = cam.intrinsics
    rng = np.random.default_rng(2)
    pc = np.column_stack([rng.uniform(-0.05, 0.05, (200, 2)), rng.uniform(0.01, 0.25, 200)])
    ours, _ = cam.project_camera_frame(pc)
    theirs, _ = cv2.fisheye.projectPoints(pc.reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                          k.camera_matrix, np.array(k.distortion))
    assert np.max(np.abs(ours - theirs.reshape(-1, 2))) < 1e-6


def test_calibration_yaml_round_trip(tmp_path):
    intr = CameraIntrinsics(width=640, height=480, fx=190.5, fy=191.25, cx=320.2, cy=239.7,
                            distortion=(-0.05, 0.01, -0.002, 0.0003), camera_name='cam7')
    path = tmp_path / 'cam7.yaml'
    intr.save_yaml(path)
    info = yaml.safe_load(path.read_text())
    assert list(info) == ['image_width', 'image_height', 'camera_name', 'camera_matrix',
                          'distortion_model', 'distortion_coefficients',
                          'rectification_matrix', 'projection_matrix']
    assert info['distortion_model'] == 'equidistant'
    assert info['camera_matrix']['rows'] == 3 and len(info['camera_matrix']['data']) == 9
    assert info['projection_matrix']['cols'] == 4
    assert CameraIntrinsics.load_yaml(path) == intr


def test_calibration_refuses_other_models(tmp_path):
    info = default_intrinsics('cam0').to_camera_info_dict()
    info['distortion_model'] = 'plumb_bob'
    info['distortion_coefficients'] = {'rows': 1, 'cols': 5, 'data': [0.0] * 5}
    with pytest.raises(ValueError):
        CameraIntrinsics.from_camera_info_dict(info)
    with pytest.raises(ValueError):
        CameraIntrinsics.from_camera_info_dict({'image_width': 320})


def test_resolution_is_a_parameter():
    small = default_intrinsics('cam0', 320, 240)
    large = default_intrinsics('cam0', 640, 480)
    assert large.fx == pytest.approx(2.0 * small.fx)
    assert small.scaled(640, 480).fx == pytest.approx(large.fx)
    cams = taclink_cameras(width=640, height=480)
    assert cams[0].intrinsics.width == 640 and cams[1].intrinsics.height == 480
