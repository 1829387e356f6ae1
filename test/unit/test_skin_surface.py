"""A taxel patch on a cylindrical link: surface <-> patch mm, normal force, MJCF placement."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tactile_arm.skin.node_config import split_names, TAXEL_SKIN_PARAMS, taxel_array_config
from tactile_arm.skin.surface import CylinderPatch, patch_placements, PatchSkin
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

ROOT = Path(__file__).resolve().parents[2]
PATCH = CylinderPatch.for_array('upper_arm', 0.06)


def test_patch_frame_and_patch_mm():
    assert (PATCH.origin_x_mm, PATCH.origin_y_mm, PATCH.size_x_mm) == (64.5, 11.0, 129.0)
    # On the centre line (frame +z), 0.1 m along: x = 64.5 mm, y = 11 + 100 mm.
    mm, normal, on_skin = PATCH.to_patch_mm([[0.0, 0.1, 0.06]], [[0.0, 0.0, -3.0]])
    np.testing.assert_allclose(mm, [[64.5, 111.0]])
    np.testing.assert_allclose(normal, [3.0])
    assert on_skin.all()
    # 30 deg around towards +x: the arc length r * pi / 6 = 31.4 mm.
    p = [0.06 * math.sin(math.pi / 6), 0.05, 0.06 * math.cos(math.pi / 6)]
    mm, _, _ = PATCH.to_patch_mm([p], [[0.0, 0.0, 0.0]])
    assert mm[0, 0] == pytest.approx(64.5 + 60.0 * math.pi / 6)
    assert mm[0, 1] == pytest.approx(61.0)


def test_to_frame_inverts_to_patch_mm_on_the_mantle():
    rng = np.random.default_rng(0)
    points_mm = np.column_stack([rng.uniform(0, 129, 50), rng.uniform(0, 220, 50)])
    frame = PATCH.to_frame(points_mm)
    np.testing.assert_allclose(np.hypot(frame[:, 0], frame[:, 2]), 0.06)
    back, _, on_skin = PATCH.to_patch_mm(frame, np.zeros_like(frame))
    np.testing.assert_allclose(back, points_mm, atol=1e-9)
    assert on_skin.all()
    normals = PATCH.outward_normal(points_mm)
    np.testing.assert_allclose(normals * 0.06, frame * [1, 0, 1], atol=1e-12)


def test_normal_force_is_the_inward_radial_part_and_caps_are_off_the_skin():
    side = [0.06, 0.1, 0.0]                   # 90 deg around: the normal is the frame's +x
    _, normal, _ = PATCH.to_patch_mm([side, side], [[-2.0, 5.0, 1.0], [2.0, 0.0, 0.0]])
    np.testing.assert_allclose(normal, [2.0, 0.0])   # shear ignored; pulling is no pressure
    _, _, on_skin = PATCH.to_patch_mm([[0.0, -0.03, 0.02]], [[0.0, 1.0, 0.0]])  # end cap
    assert not on_skin.any()


def test_patch_skin_image_peaks_under_the_contact():
    skin = PatchSkin(PATCH, TaxelArray(TaxelArrayConfig(noise_std_counts=0.0)))
    array = skin.array
    target_mm = np.array([[array.taxel_x_mm[4], array.taxel_y_mm[7]]])
    point = PATCH.to_frame(target_mm)
    normal = PATCH.outward_normal(target_mm)
    image = skin.image(point, -4.0 * normal)
    assert image.shape == (10, 6) and image.dtype == np.uint16
    assert np.unravel_index(np.argmax(image), image.shape) == (7, 4)
    assert skin.image(point, +4.0 * normal).max() == 0            # pulling: nothing
    assert skin.image(np.zeros((0, 3)), np.zeros((0, 3))).max() == 0


def test_placements_from_the_project_model():
    model = mujoco.MjModel.from_xml_path(str(ROOT / 'models' / 'whole_arm_4dof.xml'))
    placements = patch_placements(model, ('upper_arm', 'forearm'))
    assert placements['upper_arm'].radius_m == pytest.approx(0.06)
    assert placements['forearm'].radius_m == pytest.approx(0.05)
    assert placements['forearm'].body == 'forearm'
    with pytest.raises(ValueError, match='no site'):
        patch_placements(model, ('elbow',))


def test_a_patch_frame_off_the_cylinder_axis_is_refused():
    xml = '''<mujoco><worldbody><body name="link">
      <geom name="link_skin" type="cylinder" size="0.05 0.1"/>
      <site name="patch_link" pos="0.01 0 0" quat="-0.5 0.5 -0.5 0.5"/>
    </body></worldbody></mujoco>'''
    with pytest.raises(ValueError, match='cylinder axis'):
        patch_placements(mujoco.MjModel.from_xml_string(xml), ('link',))


def test_node_config_helpers():
    values = {s.name: s.default for s in TAXEL_SKIN_PARAMS}
    assert split_names(values['patches']) == ('upper_arm', 'forearm')
    with pytest.raises(ValueError, match='at least one'):
        split_names(' , ')
    with pytest.raises(ValueError, match='duplicate'):
        split_names('a,a')
    config = taxel_array_config(values, seed_offset=1)
    assert config == TaxelArrayConfig(seed=1)    # the node's defaults are the model's
