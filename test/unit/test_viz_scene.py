"""The scene markers of an MJCF (issue 12): geoms posed from joint positions, the skin, arrows."""

import mujoco
import numpy as np
import pytest

from tactile_arm.resources import model_path
from tactile_arm.sim.mjcf_gen import UR5E_JOINTS, ur5e_start_pose
from tactile_arm.sim.whole_arm_gen import JOINTS as WHOLE_ARM_JOINTS
from tactile_arm.viz.scene import (ARROW, CYLINDER, force_arrow, SceneModel, skin_depths,
                                   SPHERE_LIST)


def test_the_ur5e_scene_draws_its_geoms_without_the_skin_node_spheres():
    scene = SceneModel(model_path('ur5e_taclink'), UR5E_JOINTS)
    q = ur5e_start_pose()
    scene.set_positions(q)
    markers = scene.geom_markers()
    assert 10 < len(markers) < 100                   # the arm, the link, the gauge; no nodes
    assert scene.model.nv == 6
    by_id = {m.id: m for m in markers}
    bone = by_id[scene.model.geom('taclink_bone').id]
    assert bone.type == CYLINDER and bone.scale[2] == pytest.approx(0.26)
    # turning joint 1 moves the link's geoms about the base axis, the gauge stays
    q2 = list(q)
    q2[0] += 0.5
    before = np.array(bone.position)
    gauge_before = scene.gauge_position().copy()
    scene.set_positions(q2)
    after = np.array({m.id: m for m in scene.geom_markers()}[bone.id].position)
    assert np.hypot(*after[:2]) == pytest.approx(np.hypot(*before[:2]), abs=1e-9)
    assert np.linalg.norm(after - before) > 0.1
    np.testing.assert_allclose(scene.gauge_position(), gauge_before)
    assert '<mujoco model="ur5e_taclink">' in scene.mjcf_text


def test_the_skin_is_white_at_rest_and_red_where_pressed_in():
    scene = SceneModel(model_path('ur5e_taclink'), UR5E_JOINTS)
    scene.set_positions(ur5e_start_pose())
    nodes = np.array([[0.05, 0.0, 0.1], [0.0, 0.05, 0.1]])
    marker = scene.skin_marker(nodes, np.array([0.0, 0.02]))
    assert marker.type == SPHERE_LIST and marker.points.shape == (2, 3)
    np.testing.assert_allclose(marker.colors[0], [1, 1, 1, 1])
    np.testing.assert_allclose(marker.colors[1], [1, 0, 0, 1])
    rot, pos = scene.link_pose()
    np.testing.assert_allclose(marker.points[0], rot @ nodes[0] + pos)


def test_force_arrows_end_at_the_point_and_vanish_without_a_force():
    arrow = force_arrow('contact_estimate', np.array([0.0, 2.0, 0.0]), np.array([1.0, 0, 0]),
                        (1, 0, 0, 1), scale_m_per_N=0.1)
    assert arrow.type == ARROW and not arrow.delete
    np.testing.assert_allclose(arrow.points, [[1.0, -0.2, 0.0], [1.0, 0.0, 0.0]])
    assert force_arrow('x', np.zeros(3), np.zeros(3), (1, 0, 0, 1)).delete
    assert force_arrow('x', None, np.zeros(3), (1, 0, 0, 1)).delete
    assert force_arrow('x', np.array([np.nan, 0, 0]), np.zeros(3), (1, 0, 0, 1)).delete


def test_the_whole_arm_scene_loads_as_it_is():
    scene = SceneModel(model_path('whole_arm_4dof_obstacle'), WHOLE_ARM_JOINTS)
    scene.set_positions(np.zeros(4))
    assert scene.geom_markers() and scene.link_pose() is None
    with pytest.raises(ValueError, match='no joint'):
        SceneModel(model_path('whole_arm_4dof'), ['nope'])


def test_the_kinotex_taxels_sit_on_their_skin_cylinders_in_the_image_order():
    from tactile_arm.sim.world import SCENARIOS
    spec = SCENARIOS['whole_arm_4dof']
    scene = SceneModel(model_path('whole_arm_4dof'), spec.joints, patches=spec.patches)
    assert scene.patches == ('upper_arm', 'forearm')
    scene.set_positions(np.zeros(4))
    m, d = scene.model, scene.data
    for patch in scene.patches:
        geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f'{patch}_skin')
        radius = m.geom_size[geom][0]
        centres = scene.taxel_positions(patch)
        assert centres.shape == (60, 3) and scene.taxel_shape(patch) == (10, 6)
        # each taxel centre is on the mantle: at the skin's radius from the cylinder's axis
        rot = d.geom_xmat[geom].reshape(3, 3)
        local = (centres - d.geom_xpos[geom]) @ rot
        np.testing.assert_allclose(np.hypot(local[:, 0], local[:, 1]), radius, atol=1e-9)
        # image order: row-major (n_y, n_x); neighbours along a row are one X pitch apart
        # (21.5 mm of arc), along a column one Y pitch (22 mm along the axis)
        grid = local.reshape(10, 6, 3)
        np.testing.assert_allclose(np.abs(np.diff(grid[:, :, 2], axis=0)), 0.022, atol=1e-9)
        chord = np.linalg.norm(np.diff(grid[:, :, :2], axis=1), axis=2)
        np.testing.assert_allclose(chord, 2 * radius * np.sin(0.0215 / (2 * radius)), atol=1e-9)
        image = np.zeros((10, 6), np.uint16)
        image[3, 2] = 4095
        marker = scene.taxel_marker(patch, image)
        assert marker.ns == f'taxels_{patch}' and len(marker.points) == 60
        red = marker.colors[:, 1] < 0.1
        assert np.flatnonzero(red).tolist() == [3 * 6 + 2]
        with pytest.raises(ValueError, match='taxels'):
            scene.taxel_marker(patch, np.zeros((6, 10, 2)))


def test_skin_depths_are_the_inward_radial_displacements():
    nodes = np.array([[0.05, 0.0, 0.1], [0.0, -0.05, 0.2]])
    shift = np.array([[-0.003, 0.0, 0.01], [0.0, -0.002, 0.0]])     # in, then out
    np.testing.assert_allclose(skin_depths(nodes, shift), [0.003, -0.002])
