"""Data-driven depth map: fit on generated frames, beat a trivial baseline, save and load."""

import numpy as np
import pytest

from tactile_arm.taclink.deformation import displacements_from_depths
from tactile_arm.taclink.estimator import Status, TacLinkEstimator
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.learned import evaluate, generate_training_set, LearnedDepthMap
from tactile_arm.taclink.renderer import TacLinkRenderer

G = BarrelGeometry()


@pytest.fixture(scope='module')
def data():
    model = LearnedDepthMap(G)
    train = generate_training_set(250, seed=11, model=model)
    test = generate_training_set(60, seed=12, model=model)
    return train, test


@pytest.mark.parametrize('kind, epochs', [('ridge', 0), ('mlp', 15)])
def test_fitted_map_beats_the_trivial_baseline(data, kind, epochs):
    (x_train, y_train), (x_test, y_test) = data
    model = LearnedDepthMap(G, kind=kind, hidden=64)
    report = model.fit(x_train, y_train, epochs=epochs)
    assert report.samples == 250 * G.n_per_ring
    predicted = model.predict(x_test)
    assert predicted.shape == y_test.shape
    assert np.all(predicted >= 0.0) and np.all(predicted <= G.max_depth() + 1e-9)
    ours = evaluate(predicted, y_test)
    mean_baseline = evaluate(np.broadcast_to(y_train.mean(axis=0), y_test.shape), y_test)
    assert ours['nodal_rmse_mm'] < 0.5 * mean_baseline['nodal_rmse_mm']
    assert ours['contact_depth_rmse_mm'] < 0.3 * mean_baseline['contact_depth_rmse_mm']


def test_fit_takes_nodal_displacements(data):
    (x_train, y_train), (x_test, _) = data
    by_depth = LearnedDepthMap(G, kind='ridge').fit(x_train, y_train)
    model = LearnedDepthMap(G, kind='ridge')
    by_displacement = model.fit(x_train, np.stack([displacements_from_depths(G, d)
                                                   for d in y_train]))   # Eq. 1
    assert by_displacement.train_rmse_mm == pytest.approx(by_depth.train_rmse_mm, rel=1e-6)
    with pytest.raises(ValueError):
        model.fit(x_train, y_train[:, :10])


def test_save_and_load_round_trip(data, tmp_path):
    (x_train, y_train), (x_test, _) = data
    model = LearnedDepthMap(G, kind='mlp', hidden=32)
    model.fit(x_train[:80], y_train[:80], epochs=2)
    path = tmp_path / 'taclink_depth_map.npz'
    model.save(path)
    again = LearnedDepthMap.load(path)
    assert again.kind == 'mlp' and again.hidden == 32
    np.testing.assert_allclose(again.predict(x_test), model.predict(x_test), atol=1e-7)
    with pytest.raises(RuntimeError):
        LearnedDepthMap(G).save(tmp_path / 'unfitted.npz')
    with pytest.raises(ValueError):
        LearnedDepthMap.load(path, geometry=BarrelGeometry(n_rings=12))


def test_learned_map_drives_the_estimator(data):
    (x_train, y_train), _ = data
    model = LearnedDepthMap(G, kind='ridge')
    model.fit(x_train, y_train)
    estimator = TacLinkEstimator(G, depth_model=model)
    renderer = TacLinkRenderer(G)
    depths = np.zeros(G.n_nodes)
    depths[8 * G.n_per_ring + 5] = 0.015
    out = estimator.estimate(renderer.render_depths(depths))
    assert out.status is Status.CONTACT
    assert out.contacts[0].node in (8 * G.n_per_ring + 5, 7 * G.n_per_ring + 5,
                                    9 * G.n_per_ring + 5)
