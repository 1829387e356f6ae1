"""Synthetic skin deformation and contact extraction (Eqs. 1, 2, 5) on known depth maps."""

import numpy as np
import pytest

from tactile_arm.taclink.contacts import ALPHA_F, ContactConfig, ContactExtractor
from tactile_arm.taclink.deformation import (displacements_from_depths, generate_dataset,
                                             Indentation, nodal_depths, true_contact_depth)
from tactile_arm.taclink.geometry import BarrelGeometry

G = BarrelGeometry()


def test_indenter_depths_are_bounded_by_the_bone_and_peak_at_the_contact():
    ind = Indentation(z=G.ring_z()[7], phi=G.node_phi()[5], depth=0.04)
    depths = nodal_depths(G, [ind])
    assert np.all(depths <= G.max_depth() + 1e-12) and np.all(depths >= 0.0)
    assert np.argmax(depths) == 7 * G.n_per_ring + 5
    assert depths.max() == pytest.approx(true_contact_depth(G, ind))
    assert np.count_nonzero(depths) > 5            # the push spreads to neighbours


def test_displacements_are_inward_radial():
    depths = nodal_depths(G, [Indentation(z=0.1, phi=1.0, depth=0.01)])
    d = displacements_from_depths(G, depths)                    # Eq. 1
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), depths)
    assert np.all(np.einsum('ni,ni->n', d, G.radial_directions()) <= 0.0)
    np.testing.assert_allclose(d[:, 2], 0.0)


def test_dataset_is_seeded():
    a, _ = generate_dataset(G, 20, seed=4)
    b, scenes = generate_dataset(G, 20, seed=4)
    np.testing.assert_array_equal(a, b)
    assert len(scenes) == 20 and a.shape == (20, G.n_nodes)


def test_one_indenter_gives_one_contact_at_its_place():
    extractor = ContactExtractor(G)
    for z, phi, depth in [(0.07, 0.3, 0.012), (0.13, -2.0, 0.022), (0.21, 3.1, 0.008)]:
        ind = Indentation(z=z, phi=phi, depth=depth)
        contacts = extractor.extract(nodal_depths(G, [ind]))
        assert len(contacts) == 1
        c = contacts[0]
        assert np.linalg.norm(c.rest_location - ind.rest_point(G)) < 0.003
        assert c.force == pytest.approx(ALPHA_F * c.depth)           # Eq. 5
        np.testing.assert_allclose(np.linalg.norm(c.normal), 1.0)
        assert c.normal @ ind.normal() > 0.98                       # inward skin normal
        np.testing.assert_allclose(c.force_vector, c.force * c.normal)


def test_two_indenters_are_two_contacts_not_their_average():
    a = Indentation(z=0.06, phi=0.5, depth=0.02)
    b = Indentation(z=0.2, phi=-2.5, depth=0.012)
    contacts = ContactExtractor(G).extract(nodal_depths(G, [a, b]))
    assert len(contacts) == 2
    assert contacts[0].depth > contacts[1].depth
    assert np.linalg.norm(contacts[0].rest_location - a.rest_point(G)) < 0.003
    assert np.linalg.norm(contacts[1].rest_location - b.rest_point(G)) < 0.003
    assert not set(contacts[0].nodes) & set(contacts[1].nodes)


def test_contact_across_the_azimuth_seam_is_one_contact():
    ind = Indentation(z=0.12, phi=np.pi - 0.01, depth=0.015)
    contacts = ContactExtractor(G).extract(nodal_depths(G, [ind]))
    assert len(contacts) == 1
    assert np.linalg.norm(contacts[0].rest_location - ind.rest_point(G)) < 0.003


def test_flat_top_on_the_bone_is_one_contact():
    ind = Indentation(z=0.13, phi=1.2, depth=0.06, spread_radius=0.05)
    depths = nodal_depths(G, [ind])
    assert np.sum(np.isclose(depths, G.max_depth())) > 3            # clipped plateau
    noisy = depths + np.random.default_rng(0).normal(0.0, 2e-4, depths.shape)
    assert len(ContactExtractor(G).extract(noisy)) == 1


def test_threshold_is_a_parameter():
    depths = nodal_depths(G, [Indentation(z=0.1, phi=0.0, depth=0.004)])
    assert ContactExtractor(G).extract(depths) == ()                # paper: from about 5 mm
    low = ContactConfig(contact_threshold=0.003, node_threshold=0.001)
    assert len(ContactExtractor(G, low).extract(depths)) == 1
    with pytest.raises(ValueError):
        ContactConfig(contact_threshold=0.001, node_threshold=0.002)
