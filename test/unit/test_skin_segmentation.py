"""Watershed rule and centre of gravity (paper 000, Sec. 2, Eq. 1, Table 1)."""

import numpy as np
import pytest

from tactile_arm.skin.segmentation import (
    centre_of_gravity, WatershedConfig, WatershedSegmenter)
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

# Table 1 as printed, rows in increasing Y (91, 113, 135, 157), columns X = 43, 75, 106.
TABLE1_X_MM = np.array([43.0, 75.0, 106.0])
TABLE1_Y_MM = np.array([91.0, 113.0, 135.0, 157.0])
TABLE1_INTENSITY = np.array([[553, 796, 0],
                             [56, 859, 463],
                             [26, 1303, 755],
                             [0, 114, 190]])


def check_watershed_rule(f: np.ndarray, labels: np.ndarray, config: WatershedConfig) -> None:
    """Every labelled taxel is a seed or has a >= neighbour in its own region (the paper)."""
    seeds = WatershedSegmenter(config).local_maxima(f)
    seed_taxels = {t for plateau in seeds for t in plateau}
    n_rows, n_cols = f.shape
    for r in range(n_rows):
        for c in range(n_cols):
            lab = labels[r, c]
            if f[r, c] < config.noise_threshold:
                assert lab == 0
            if lab == 0 or (r, c) in seed_taxels:
                continue
            ok = any(labels[nr, nc] == lab and f[nr, nc] >= f[r, c]
                     for nr in range(max(r - 1, 0), min(r + 2, n_rows))
                     for nc in range(max(c - 1, 0), min(c + 2, n_cols)) if (nr, nc) != (r, c))
            assert ok, f'taxel {(r, c)} joined region {lab} against the rule'


def test_table1_centroid_of_the_printed_grid():
    segmenter = WatershedSegmenter(WatershedConfig(noise_threshold=1.0, min_peak_intensity=1.0))
    regions = segmenter.contact_regions(TABLE1_INTENSITY, TABLE1_X_MM, TABLE1_Y_MM)
    assert len(regions) == 1                                   # one local maximum: 1303
    region = regions[0]
    assert region.seed == (2, 1) and region.peak_intensity == 1303
    assert region.n_taxels == 10                               # every non-zero taxel joins
    np.testing.assert_array_equal(region.mask, TABLE1_INTENSITY > 0)
    cog = region.centre
    assert cog.sum_f == 5115
    assert cog.sum_xf == 406953                                 # the paper prints 482985
    assert cog.sum_yf == 607541                                 # the paper prints 607541
    assert cog.x_c == pytest.approx(79.5607, abs=1e-4)          # the paper prints 94.4
    assert cog.y_c == pytest.approx(118.7763, abs=1e-4)         # the paper prints 118.8


def test_table1_paper_sums_disagree_in_x_only():
    mask = TABLE1_INTENSITY > 0
    printed = centre_of_gravity(TABLE1_INTENSITY, mask, TABLE1_X_MM, TABLE1_Y_MM)
    # y agrees with the paper to its printed digit; x does not.
    assert round(printed.y_c, 1) == 118.8
    assert round(printed.x_c, 1) != 94.4
    # The paper's x sum is exactly that of X = 43, 75, 160 (106 with transposed digits) ...
    transposed = centre_of_gravity(TABLE1_INTENSITY, mask, [43.0, 75.0, 160.0], TABLE1_Y_MM)
    assert transposed.sum_xf == 482985
    # ... and its x_c = 94.4 follows from that sum: 482985 / 5115.
    assert round(transposed.x_c, 1) == 94.4


def test_rule_holds_on_table1_and_on_simulated_images():
    config = WatershedConfig()
    segmenter = WatershedSegmenter(config)
    check_watershed_rule(TABLE1_INTENSITY.astype(float),
                         segmenter.segment(TABLE1_INTENSITY), config)
    array = TaxelArray(TaxelArrayConfig(seed=3))
    rng = np.random.default_rng(11)
    for _ in range(50):
        k = int(rng.integers(1, 4))
        points = rng.uniform([0.0, 0.0], [129.0, 220.0], size=(k, 2))
        image = array.intensity(points, rng.uniform(0.5, 15.0, size=k))
        check_watershed_rule(image.astype(float), segmenter.segment(image), config)


def test_below_noise_threshold_never_joins():
    f = np.array([[0, 10, 30, 10],
                  [0, 25, 100, 19],
                  [0, 10, 30, 10]])
    labels = WatershedSegmenter(WatershedConfig(noise_threshold=20.0)).segment(f)
    np.testing.assert_array_equal(labels, (f >= 20).astype(np.int32))


def test_two_contacts_give_two_regions_and_accurate_centroids():
    array = TaxelArray(TaxelArrayConfig(seed=5))
    segmenter = WatershedSegmenter()
    truth = np.array([[40.0, 60.0], [90.0, 160.0]])
    image = array.intensity(truth, [5.0, 8.0])
    regions = segmenter.contact_regions(image, array.taxel_x_mm, array.taxel_y_mm)
    assert len(regions) == 2
    assert regions[0].peak_intensity >= regions[1].peak_intensity   # label 1 = strongest
    found = sorted(r.contact_point for r in regions)
    for point, expected in zip(found, truth):
        assert np.hypot(*(np.array(point) - expected)) < 2.0      # mm


def test_centroid_error_over_the_patch_interior():
    """Target of issue 3: <= 5 mm mean with the 21.5 mm pitch; we get well under 1 mm."""
    array = TaxelArray(TaxelArrayConfig(seed=9))
    segmenter = WatershedSegmenter()
    rng = np.random.default_rng(2)
    errors = []
    for _ in range(200):
        point = rng.uniform([25.0, 25.0], [104.0, 195.0])
        image = array.intensity([point], [rng.uniform(2.0, 15.0)])
        regions = segmenter.contact_regions(image, array.taxel_x_mm, array.taxel_y_mm)
        assert len(regions) == 1
        errors.append(np.hypot(*(np.array(regions[0].contact_point) - point)))
    assert np.mean(errors) < 1.0 and np.max(errors) < 3.0


def test_plateau_is_one_seed_and_ties_are_deterministic():
    f = np.array([[0, 0, 0, 0, 0],
                  [0, 50, 80, 50, 0],
                  [0, 80, 80, 80, 0],
                  [0, 50, 80, 50, 0]])
    segmenter = WatershedSegmenter()
    maxima = segmenter.local_maxima(f)
    assert len(maxima) == 1 and len(maxima[0]) == 5            # the 80-plateau is one seed
    labels = segmenter.segment(f)
    np.testing.assert_array_equal(labels, (f >= 20).astype(np.int32))


def test_equal_intensity_joins_greater_or_equal():
    # A shoulder of equal taxels below the peak: each 60 joins through an equal neighbour.
    f = np.array([[100, 60, 60, 60, 30]])
    np.testing.assert_array_equal(WatershedSegmenter().segment(f)[0], [1, 1, 1, 1, 1])
    # A taxel higher than all its labelled neighbours never joins from below: the 50 is a
    # maximum too weak to seed (min_peak_intensity 60), and the 30 valley cannot carry it.
    g = np.array([[100, 30, 50]])
    weak_seeds = WatershedSegmenter(WatershedConfig(noise_threshold=20.0,
                                                    min_peak_intensity=60.0))
    np.testing.assert_array_equal(weak_seeds.segment(g)[0], [1, 1, 0])


def test_watershed_taxel_goes_to_its_highest_neighbour_then_smaller_label():
    # Two peaks; the middle column (60) touches both regions.
    f = np.array([[0, 0, 0, 0, 0],
                  [90, 70, 60, 80, 100],
                  [0, 0, 0, 0, 0]])
    labels = WatershedSegmenter().segment(f)
    # Labels: 1 = the 100 peak, 2 = the 90 peak. The 60 taxel: highest >= neighbour is 80 (1).
    np.testing.assert_array_equal(labels[1], [2, 2, 1, 1, 1])
    # Equal neighbours on both sides: the smaller label (the higher peak) wins.
    g = np.array([[90, 70, 60, 70, 100]])
    np.testing.assert_array_equal(WatershedSegmenter().segment(g)[0], [2, 2, 1, 1, 1])
    # And the result does not depend on how the image is mirrored, except for that tie.
    h = np.array([[100, 70, 60, 80, 90]])
    np.testing.assert_array_equal(WatershedSegmenter().segment(h)[0], [1, 1, 2, 2, 2])


def test_weak_maxima_seed_no_region():
    f = np.zeros((10, 6))
    f[4, 3] = 30.0                      # above the noise threshold, below min_peak_intensity
    segmenter = WatershedSegmenter(WatershedConfig(noise_threshold=20.0,
                                                   min_peak_intensity=40.0))
    assert segmenter.contact_regions(f, np.arange(6.0), np.arange(10.0)) == []
    noise = TaxelArray(TaxelArrayConfig(seed=1)).intensity(np.zeros((0, 2)), np.zeros(0))
    assert segmenter.segment(noise).max() == 0


def test_bad_images_are_refused():
    segmenter = WatershedSegmenter()
    with pytest.raises(ValueError):
        segmenter.segment(np.zeros(6))
    with pytest.raises(ValueError):
        segmenter.segment(np.full((10, 6), np.nan))
    with pytest.raises(ValueError):
        centre_of_gravity(np.ones((10, 6)), np.ones((10, 6), bool), np.arange(5), np.arange(10))
    with pytest.raises(ValueError):
        WatershedConfig(noise_threshold=0.0)
