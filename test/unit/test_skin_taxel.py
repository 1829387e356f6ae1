"""Kinotex-like taxel patch: geometry, spread, range, noise, quantisation (paper 000, Sec. 2)."""

import numpy as np
import pytest

from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

NOISELESS = TaxelArrayConfig(noise_std_counts=0.0)


def test_patch_geometry_matches_the_paper():
    array = TaxelArray()
    assert array.config.shape == (10, 6)                       # rows = Y (10), cols = X (6)
    np.testing.assert_allclose(np.diff(array.taxel_x_mm), 21.5)
    np.testing.assert_allclose(np.diff(array.taxel_y_mm), 22.0)
    assert array.taxel_x_mm[0] == pytest.approx(10.75)
    assert array.taxel_y_mm[-1] == pytest.approx(209.0)
    assert array.config.size_mm == pytest.approx((129.0, 220.0))
    centres = array.taxel_centres_mm()
    assert centres.shape == (10, 6, 2)
    assert tuple(centres[3, 2]) == pytest.approx((array.taxel_x_mm[2], array.taxel_y_mm[3]))


def test_image_dtype_shape_and_peak_position():
    array = TaxelArray(NOISELESS)
    x, y = array.taxel_x_mm[2], array.taxel_y_mm[6]
    image = array.intensity([[x, y]], [4.0])
    assert image.dtype == np.uint16 and image.shape == (10, 6)
    assert np.unravel_index(np.argmax(image), image.shape) == (6, 2)
    # Symmetric spread: the two X neighbours are equal, the Y neighbours are equal.
    assert image[6, 1] == image[6, 3]
    assert image[5, 2] == image[7, 2]
    # Gaussian kernel, s = 15 mm: the X neighbour gets exp(-21.5^2 / (2 15^2)) of the peak.
    assert image[6, 1] / image[6, 2] == pytest.approx(np.exp(-21.5 ** 2 / 450.0), rel=5e-3)


def test_sum_of_intensity_is_counts_per_newton_times_force():
    array = TaxelArray(NOISELESS)
    image = array.intensity([[60.0, 105.0]], [6.0])
    # Inside the patch the sampled kernel sums to 1 to well under 1 %.
    assert image.sum() == pytest.approx(500.0 * 6.0, rel=0.01)
    assert array.load_from_intensity(image).sum() == pytest.approx(6.0, rel=0.01)


def test_boussinesq_kernel_has_unit_integral_and_heavier_tails():
    gauss = TaxelArray(NOISELESS)
    bous = TaxelArray(TaxelArrayConfig(noise_std_counts=0.0, spread_model='boussinesq',
                                       spread_mm=15.0))
    r2 = np.linspace(0.0, 600.0, 60001) ** 2
    r = np.sqrt(r2)
    integral = np.trapezoid(bous.kernel(r2) * 2.0 * np.pi * r, r)
    assert integral == pytest.approx(1.0, rel=1e-3)
    assert bous.kernel(np.array(60.0 ** 2)) > gauss.kernel(np.array(60.0 ** 2))


def test_contacts_superpose_linearly():
    array = TaxelArray(NOISELESS)
    a = array.taxel_load([[30.0, 50.0]], [3.0])
    b = array.taxel_load([[90.0, 170.0]], [5.0])
    both = array.taxel_load([[30.0, 50.0], [90.0, 170.0]], [3.0, 5.0])
    np.testing.assert_allclose(both, a + b, rtol=1e-12)


def test_saturation_clips_at_12_bits():
    array = TaxelArray(NOISELESS)
    image = array.intensity([[64.5, 110.0]], [200.0])
    assert image.max() == 4095
    assert array.saturated(image).sum() >= 1
    assert not array.saturated(array.intensity([[64.5, 110.0]], [1.0])).any()


def test_quantisation_rounds_to_counts():
    array = TaxelArray(NOISELESS)
    load = array.taxel_load([[50.0, 80.0]], [2.0])
    image = array.intensity([[50.0, 80.0]], [2.0])
    np.testing.assert_array_equal(image, np.rint(500.0 * load).astype(np.uint16))


def test_noise_is_seeded_and_has_the_configured_std():
    config = TaxelArrayConfig(noise_std_counts=4.0, seed=7)
    contact = ([[60.0, 100.0]], [5.0])
    first = TaxelArray(config).intensity(*contact)
    again = TaxelArray(config).intensity(*contact)
    np.testing.assert_array_equal(first, again)
    other = TaxelArray(TaxelArrayConfig(noise_std_counts=4.0, seed=8)).intensity(*contact)
    assert not np.array_equal(first, other)
    # Far from the contact the load is ~0, so clipping at 0 halves the noise: use a bias.
    noisy = TaxelArray(config)
    clean = 500.0 * noisy.taxel_load(*contact)
    diffs = np.concatenate([noisy.intensity(*contact)[clean > 50.0]
                            - np.rint(clean[clean > 50.0]) for _ in range(300)])
    assert np.std(diffs) == pytest.approx(np.sqrt(4.0 ** 2 + 1.0 / 12.0), rel=0.1)


def test_bad_input_is_refused():
    array = TaxelArray()
    with pytest.raises(ValueError):
        array.intensity([[10.0, 10.0]], [1.0, 2.0])
    with pytest.raises(ValueError):
        array.intensity([[np.nan, 10.0]], [1.0])
    with pytest.raises(ValueError):
        array.intensity([[10.0, 10.0]], [-1.0])
    with pytest.raises(ValueError):
        TaxelArrayConfig(spread_model='cauchy')
    with pytest.raises(ValueError):
        TaxelArrayConfig(intensity_bits=17)
    # No contact: zero load, and the image is noise only (4 counts rms, clipped at 0).
    assert array.taxel_load(np.zeros((0, 2)), np.zeros(0)).sum() == 0.0
    assert array.intensity(np.zeros((0, 2)), np.zeros(0)).max() < 20
