"""TacLink estimation end to end: rendered frames of known deformations in, contacts out."""

import numpy as np
import pytest

from tactile_arm.taclink.contacts import ALPHA_F
from tactile_arm.taclink.deformation import (displacements_from_depths, Indentation,
                                             nodal_depths, random_indentations)
from tactile_arm.taclink.estimator import (check_image, EstimatorConfig, Fault,
                                           FrozenImageCheck, Status, TacLinkEstimator)
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.renderer import TacLinkRenderer

G = BarrelGeometry()


@pytest.fixture(scope='module')
def renderer():
    return TacLinkRenderer(G)


@pytest.fixture()
def estimator():
    return TacLinkEstimator(G)


def test_depth_and_location_of_random_indenters(renderer, estimator):
    rng = np.random.default_rng(2024)
    depth_err, loc_err = [], []
    for _ in range(40):
        truth = np.zeros(G.n_nodes)
        while truth.max() < 0.0055:                # above the 5 mm contact threshold
            ind = random_indentations(rng, G, 1, (0.005, 0.025))[0]
            truth = nodal_depths(G, [ind])
        out = estimator.estimate(renderer.render_depths(truth))
        assert out.status is Status.CONTACT
        depth_err.append(out.contact_depth - truth.max())            # Eq. 2
        loc_err.append(np.linalg.norm(out.contacts[0].rest_location - ind.rest_point(G)))
    depth_err, loc_err = np.array(depth_err), np.array(loc_err)
    assert np.sqrt(np.mean(depth_err ** 2)) < 0.001                 # <= 1 mm RMS
    assert np.mean(loc_err) < 0.003 and np.percentile(loc_err, 90) < 0.005


def test_calibration_like_press_sweep(renderer, estimator):
    """The fixture pressed at the centre in 1 mm steps from 5 to 25 mm (Sec. IV-A)."""
    errors = []
    for depth_mm in range(5, 26):
        ind = Indentation(z=0.5 * G.length, phi=0.0, depth=depth_mm * 1e-3)
        truth = nodal_depths(G, [ind])
        out = estimator.estimate(renderer.render_depths(truth))
        errors.append(out.contact_depth - truth.max())
        if truth.max() < 0.0055:                   # the nodes beside the centre: < 5 mm
            continue
        c = out.contacts[0]
        assert c.force == pytest.approx(ALPHA_F * c.depth)          # Eq. 5
        assert c.normal @ ind.normal() > 0.99
        assert np.linalg.norm(c.rest_location - ind.rest_point(G)) < 0.005
    assert np.sqrt(np.mean(np.square(errors))) < 0.001


def test_nodal_displacements(renderer, estimator):
    truth = nodal_depths(G, [Indentation(z=0.07, phi=-1.0, depth=0.018)])
    out = estimator.estimate(renderer.render_depths(truth))
    d_true = displacements_from_depths(G, truth)                    # Eq. 1
    assert out.nodal_displacements.shape == (G.n_nodes, 3)
    assert np.sqrt(np.mean(np.sum((out.nodal_displacements - d_true) ** 2, axis=1))) < 5e-4
    assert out.observed.mean() > 0.97


def test_two_contacts_are_reported_separately(renderer, estimator):
    a = Indentation(z=0.07, phi=0.8, depth=0.02)
    b = Indentation(z=0.19, phi=-2.3, depth=0.012)
    out = estimator.estimate(renderer.render_depths(nodal_depths(G, [a, b])))
    assert out.status is Status.CONTACT and len(out.contacts) == 2
    first, second = out.contacts
    assert np.linalg.norm(first.rest_location - a.rest_point(G)) < 0.005
    assert np.linalg.norm(second.rest_location - b.rest_point(G)) < 0.005
    assert first.depth == pytest.approx(nodal_depths(G, [a]).max(), abs=1e-3)
    assert second.depth == pytest.approx(nodal_depths(G, [b]).max(), abs=1e-3)


def test_undeformed_skin_is_no_contact(renderer, estimator):
    out = estimator.estimate(renderer.render(G.marker_rest_positions()))
    assert out.status is Status.NO_CONTACT and out.ok
    assert out.contacts == () and out.force == 0.0
    assert out.contact_depth < 0.001


def test_shallow_press_is_below_the_threshold(renderer, estimator):
    truth = nodal_depths(G, [Indentation(z=0.13, phi=0.0, depth=0.003)])
    assert estimator.estimate(renderer.render_depths(truth)).status is Status.NO_CONTACT


def _fault(out):
    assert out.status is Status.FAULT and not out.ok
    assert out.contacts == () and np.isnan(out.contact_depth) and np.isnan(out.force)
    assert np.isnan(out.nodal_depths).all() and not out.observed.any()
    return {f.fault for f in out.faults}


def test_wrong_size_and_encoding_are_faults(renderer, estimator):
    good = renderer.render(G.marker_rest_positions())
    assert _fault(estimator.estimate((good[0][:200], good[1]))) == {Fault.WRONG_SIZE}
    assert _fault(estimator.estimate((good[0].astype(np.float32), good[1]))) == {
        Fault.WRONG_ENCODING}
    assert _fault(estimator.estimate(good, encodings=('rgb8', 'mono8'))) == {
        Fault.WRONG_ENCODING}
    assert check_image(good[0], 320, 240, 'mono8') is None


def test_dark_and_sparse_images_are_faults(renderer, estimator):
    good = renderer.render(G.marker_rest_positions())
    dark = np.full_like(good[0], 12)
    assert _fault(estimator.estimate((good[0], dark))) == {Fault.ALL_DARK}
    sparse = good[1].copy()
    sparse[:, :210] = 12                            # most of the view lost: too few markers
    faults = estimator.estimate((good[0], sparse)).faults
    assert [f.fault for f in faults] == [Fault.TOO_FEW_MARKERS]
    assert faults[0].camera == 'taclink_cam1' and 'markers found' in faults[0].reason


def test_frozen_camera_is_a_fault(renderer):
    estimator = TacLinkEstimator(G, config=EstimatorConfig(frozen_frames=3))
    fresh = [renderer.render(G.marker_rest_positions()) for _ in range(4)]
    stuck = fresh[0][1]
    for i in range(3):
        assert estimator.estimate((fresh[i][0], stuck)).ok
    assert _fault(estimator.estimate((fresh[3][0], stuck))) == {Fault.FROZEN}
    estimator.reset()
    assert estimator.estimate((fresh[3][0], stuck)).ok


def test_frozen_check_counts_repeats():
    check = FrozenImageCheck(2)
    a, b = np.zeros((4, 4), np.uint8), np.ones((4, 4), np.uint8)
    assert [check.update(x) for x in (a, a, a, b, b)] == [False, False, True, False, False]


def test_spoke_tables_of_shared_and_separate_lenses_agree(renderer, estimator):
    truth = nodal_depths(G, [Indentation(z=0.11, phi=2.0, depth=0.02)])
    blobs, _ = estimator.detect(renderer.render_depths(truth))
    inverse = estimator.depth_model
    assert inverse._shared_lens
    shared = inverse.spoke_table(blobs)
    inverse._shared_lens = False
    separate = inverse.spoke_table(blobs)
    inverse._shared_lens = True
    np.testing.assert_array_equal(shared[1], separate[1])
    np.testing.assert_allclose(shared[0], separate[0], equal_nan=True)
