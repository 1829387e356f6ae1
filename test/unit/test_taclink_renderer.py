"""TacLink marker images: rendering, occlusion, and detection of the markers."""

import numpy as np
import pytest

from tactile_arm.taclink.deformation import deformed_markers, Indentation, nodal_depths
from tactile_arm.taclink.detector import detect_markers, DetectorConfig, match_to_reference
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer

G = BarrelGeometry()


@pytest.fixture(scope='module')
def renderer():
    return TacLinkRenderer(G)


def _detection_errors(renderer, markers):
    """Per camera: pixel error of each visible marker's blob (inf when not found)."""
    errors = []
    for r in renderer.renderers:
        image = r.render(markers)
        truth, inside = r.camera.project(markers[r.visible(markers)])
        blobs = detect_markers(image)
        match, shift = match_to_reference(blobs.centroids, truth[inside], gate_px=1.5)
        err = np.where(match >= 0, np.linalg.norm(shift, axis=1), np.inf)
        errors.append((err, len(blobs)))
    return errors


def test_images_are_mono8_of_the_camera_size(renderer):
    images = renderer.render(G.marker_rest_positions())
    for image, cam in zip(images, renderer.cameras):
        assert image.dtype == np.uint8
        assert image.shape == (cam.intrinsics.height, cam.intrinsics.width)
    small = TacLinkRenderer(G, config=RenderConfig()).renderers[0]
    assert small.render(G.marker_rest_positions()).shape == (240, 320)


def test_rest_skin_detects_every_marker_sub_pixel(renderer):
    for err, n_blobs in _detection_errors(renderer, G.marker_rest_positions()):
        assert np.isfinite(err).all()              # every visible marker found
        assert n_blobs == err.size                 # and no extra blob
        assert np.sqrt(np.mean(err ** 2)) < 0.2    # px RMS
        assert err.max() < 0.6


def test_deformed_skin_detects_visible_markers_sub_pixel(renderer):
    depths = nodal_depths(G, [Indentation(z=0.09, phi=0.4, depth=0.02),
                              Indentation(z=0.2, phi=2.6, depth=0.012)])
    for err, n_blobs in _detection_errors(renderer, deformed_markers(G, depths)):
        found = np.isfinite(err)
        assert found.mean() > 0.98                 # touching blobs may merge
        assert np.sqrt(np.mean(err[found] ** 2)) < 0.25


def test_field_and_occlusion():
    r0 = TacLinkRenderer(G).renderers[0]
    rest = G.marker_rest_positions()
    seen = r0.visible(rest).reshape(G.n_rings, G.n_per_ring)
    # cam0 sees the rings of its 60 % of the barrel, all of them at rest.
    assert seen[:10].all() and not seen[10:].any()
    # A deep dent at ring 5 hides the rings behind it on its azimuth, not elsewhere.
    depths = np.zeros(G.n_nodes)
    depths[5 * G.n_per_ring + 3] = G.max_depth()[5 * G.n_per_ring + 3]
    seen = r0.visible(deformed_markers(G, depths)).reshape(G.n_rings, G.n_per_ring)
    assert seen[5, 3] and not seen[6:10, 3].all()
    assert seen[:10, 4].all()


def test_noise_is_seeded_and_frames_differ():
    rest = G.marker_rest_positions()
    a = TacLinkRenderer(G, config=RenderConfig(seed=3)).renderers[0]
    b = TacLinkRenderer(G, config=RenderConfig(seed=3)).renderers[0]
    first = [a.render(rest) for _ in range(3)]
    second = [b.render(rest) for _ in range(3)]
    for x, y in zip(first, second):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(first[0], first[1])
    assert not np.array_equal(first[1], first[2])


def test_shading_dims_far_markers():
    r0 = TacLinkRenderer(G, config=RenderConfig(noise_sigma=0.0)).renderers[0]
    image = r0.render(G.marker_rest_positions()).astype(float)
    px, _ = r0.camera.project(G.marker_rest_positions())
    peak = image[np.rint(px[:, 1]).astype(int).clip(0, 239),
                 np.rint(px[:, 0]).astype(int).clip(0, 319)].reshape(G.n_rings, -1)
    assert peak[1].mean() > peak[9].mean() > DetectorConfig().threshold


def test_nodes_and_depths_render_the_same_skin():
    depths = nodal_depths(G, [Indentation(z=0.15, phi=-0.7, depth=0.014)])
    nodes = G.node_rest_positions() - depths[:, None] * G.radial_directions()
    a = TacLinkRenderer(G, config=RenderConfig(seed=5)).render_nodes(nodes)
    b = TacLinkRenderer(G, config=RenderConfig(seed=5)).render_depths(depths)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_render_refuses_wrong_marker_count(renderer):
    with pytest.raises(ValueError):
        renderer.renderers[0].render(np.zeros((10, 3)))
