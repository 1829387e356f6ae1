"""Optical joint torque sensor: range, resolution, non-linearity, noise, saturation (paper 000)."""

import numpy as np
import pytest

from tactile_arm.torque.calibration import fit_best_line, nonlinearity_pct_fs
from tactile_arm.torque.optical_sensor import (
    OpticalTorqueSensor, OpticalTorqueSensorConfig, PAPER_RANGES_NM, PAPER_RESOLUTIONS_NM,
    paper_sensor_configs, tanh_shape_for_nonlinearity, TorqueSensorArray)


def test_paper_ranges_and_resolutions():
    configs = paper_sensor_configs()
    assert [c.range_nm for c in configs] == [12.5, 10.5, 4.5, 4.5]
    assert [c.resolution_nm for c in configs] == [10.77e-3, 9.02e-3, 4.31e-3, 4.31e-3]


def test_the_resolutions_are_not_range_over_a_power_of_two():
    bits = np.log2(2.0 * np.array(PAPER_RANGES_NM) / np.array(PAPER_RESOLUTIONS_NM))
    np.testing.assert_allclose(bits, [11.181, 11.185, 11.028, 11.028], atol=1e-3)
    assert np.all(np.abs(bits - np.rint(bits)) > 0.02)


def test_12_bit_10_v_adc_gives_the_paper_resolutions_with_a_2_to_8_v_swing():
    for config in paper_sensor_configs():
        sensor = OpticalTorqueSensor(config)
        assert sensor.lsb_v == pytest.approx(10.0 / 4096)
        # Resolution = LSB / gain of the best-fit line.
        assert sensor.lsb_v / sensor.gain_v_per_nm == pytest.approx(config.resolution_nm)
        u_low, u_high = sensor.output_voltage([-config.range_nm, config.range_nm])
        assert 2.0 < u_low < 3.0 and 7.0 < u_high < 8.0          # Fig. 2b: about 2-8 V
        assert sensor.output_voltage(0.0) == pytest.approx(5.0)


def test_transfer_curve_nonlinearity_is_2_5_pct_fs_on_the_design_loads():
    for config in paper_sensor_configs():
        sensor = OpticalTorqueSensor(config)
        torque = np.linspace(-config.range_nm, config.range_nm, config.design_points)
        voltage = sensor.output_voltage(torque)
        gain, offset = fit_best_line(torque, voltage)
        assert gain == pytest.approx(sensor.gain_v_per_nm, rel=1e-9)
        assert offset == pytest.approx(5.0, abs=1e-9)
        assert nonlinearity_pct_fs(torque, voltage, gain, offset) == pytest.approx(2.5, abs=1e-6)
    assert tanh_shape_for_nonlinearity(2.5) == pytest.approx(0.7197, abs=1e-3)
    assert tanh_shape_for_nonlinearity(0.0) == 0.0


def test_curve_is_monotonic_and_softly_saturates_inside_the_adc():
    sensor = OpticalTorqueSensor(paper_sensor_configs()[0])
    voltage = sensor.output_voltage(np.linspace(-60.0, 60.0, 2001))
    assert np.all(np.diff(voltage) > 0.0)
    assert 0.0 < voltage.min() and voltage.max() < 10.0


def test_linear_sensor_without_nonlinearity():
    config = OpticalTorqueSensorConfig(nonlinearity_pct_fs=0.0, noise_std_v=0.0)
    sensor = OpticalTorqueSensor(config)
    torque = np.linspace(-4.5, 4.5, 7)
    np.testing.assert_allclose(sensor.output_voltage(torque) - 5.0,
                               sensor.gain_v_per_nm * torque, atol=1e-12)
    # With a noise-free linear curve the nominal line reads to within half a resolution.
    reading = sensor.read(torque)
    np.testing.assert_allclose(reading.torque_nm, torque, atol=0.5 * config.resolution_nm + 1e-12)


def test_quantisation_steps_are_one_resolution():
    config = OpticalTorqueSensorConfig(nonlinearity_pct_fs=0.0, noise_std_v=0.0)
    sensor = OpticalTorqueSensor(config)
    readings = sensor.read(np.linspace(-1.0, 1.0, 5001)).torque_nm
    steps = np.diff(np.unique(readings))
    np.testing.assert_allclose(steps, config.resolution_nm, rtol=1e-9)


def test_noise_is_seeded_with_the_configured_std():
    config = OpticalTorqueSensorConfig(noise_std_v=5e-3, seed=4)
    first = OpticalTorqueSensor(config).read(np.zeros(4000))
    again = OpticalTorqueSensor(config).read(np.zeros(4000))
    np.testing.assert_array_equal(first.adc_code, again.adc_code)
    assert np.std(first.voltage_v) == pytest.approx(5e-3, rel=0.1)


def test_saturation_is_flagged_outside_the_range():
    sensor = OpticalTorqueSensor(paper_sensor_configs()[3])   # elbow, +-4.5 N m
    reading = sensor.read(np.array([0.0, 3.0, -4.0, 5.5, -7.0, 40.0]))
    np.testing.assert_array_equal(reading.saturated, [False, False, False, True, True, True])


def test_sensor_array_reads_each_joint():
    array = TorqueSensorArray()
    assert array.names == ['J1', 'J2', 'J3', 'J4']
    tau = np.array([6.0, -5.0, 2.0, -1.0])
    reading = array.read(tau)
    # Nominal line calibration: within the 2.5 % FS band of each sensor (span 2 R).
    band = 0.026 * 2.0 * np.array(PAPER_RANGES_NM)
    assert np.all(np.abs(reading.torque_nm - tau) < band)
    assert not reading.saturated.any()
    with pytest.raises(ValueError):
        array.read(np.zeros(3))
    with pytest.raises(ValueError):
        array.read(np.array([np.nan, 0.0, 0.0, 0.0]))


def test_bad_configs_are_refused():
    with pytest.raises(ValueError):
        OpticalTorqueSensorConfig(range_nm=-1.0)
    with pytest.raises(ValueError):
        OpticalTorqueSensorConfig(adc_bits=8)                 # a 4.5 N m swing needs > 10 V
    with pytest.raises(ValueError):
        OpticalTorqueSensorConfig(zero_voltage_v=12.0)
