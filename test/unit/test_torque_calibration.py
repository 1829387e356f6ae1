"""Reference-weight calibration, best-fit line, % FS, YAML and Fig. 2b data (paper 000)."""

import numpy as np
import pytest
import yaml

from tactile_arm.torque.calibration import (
    calibrate, calibration_plot_data, CalibrationProcedure, fit_best_line, nonlinearity_pct_fs,
    plot_calibration, read_calibration_yaml, reference_loads, STANDARD_GRAVITY,
    TorqueCalibration, write_calibration_yaml)
from tactile_arm.torque.optical_sensor import OpticalTorqueSensor, paper_sensor_configs


def test_reference_loads_are_m_g_l_over_the_range():
    procedure = CalibrationProcedure(lever_arm_m=0.25, n_weights=10)
    masses, torque = reference_loads(procedure, 4.5)
    assert masses.size == 21 and torque[10] == 0.0
    np.testing.assert_allclose(torque, masses * STANDARD_GRAVITY * 0.25)
    assert torque.min() == pytest.approx(-4.5) and torque.max() == pytest.approx(4.5)
    assert masses.max() == pytest.approx(4.5 / (9.80665 * 0.25))        # 1.835 kg
    explicit = CalibrationProcedure(lever_arm_m=0.1, masses_kg=(0.5, -0.5, 0.0, 1.0))
    masses, torque = reference_loads(explicit, 4.5)
    np.testing.assert_allclose(torque, np.array([-0.5, 0.0, 0.5, 1.0]) * 0.980665)


def test_best_fit_line_and_nonlinearity_on_known_data():
    torque = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    voltage = 5.0 + 0.5 * torque
    assert fit_best_line(torque, voltage) == pytest.approx((0.5, 5.0))
    assert nonlinearity_pct_fs(torque, voltage, 0.5, 5.0) == pytest.approx(0.0, abs=1e-12)
    # Bump one point by 0.02 V: the deviation from the refitted line, over the 2 V span.
    bumped = voltage.copy()
    bumped[4] += 0.02
    gain, offset = fit_best_line(torque, bumped)
    # By hand: slope 0.5 + 0.02 * 2 / 10 = 0.504, offset 5 + 0.02 / 5 = 5.004; the largest
    # deviation is at T = 2: 6.02 - (5.004 + 1.008) = 0.008 V, over the span 0.504 * 4 V.
    assert (gain, offset) == pytest.approx((0.504, 5.004))
    assert nonlinearity_pct_fs(torque, bumped, gain, offset) == pytest.approx(
        100.0 * 0.008 / (0.504 * 4.0))
    with pytest.raises(ValueError):
        fit_best_line(np.ones(3), np.ones(3))


@pytest.mark.parametrize('index', [0, 1, 2, 3])
def test_procedure_reproduces_the_paper_figures(index):
    config = paper_sensor_configs()[index]
    result = calibrate(OpticalTorqueSensor(config), CalibrationProcedure())
    cal = result.calibration
    assert cal.nonlinearity_pct_fs == pytest.approx(2.5, abs=0.05)      # paper: 2.5 % FS
    assert cal.resolution_nm == pytest.approx(config.resolution_nm, rel=0.005)
    assert cal.offset_v == pytest.approx(5.0, abs=2e-3)
    assert result.summary() == {'name': config.name,
                                'nonlinearity_pct_fs': cal.nonlinearity_pct_fs,
                                'resolution_Nm': cal.resolution_nm}


def test_polynomial_correction_removes_most_of_the_nonlinearity():
    config = paper_sensor_configs()[0]
    torque = np.linspace(-config.range_nm, config.range_nm, 301)
    errors = {}
    for degree in (1, 5):
        cal = calibrate(OpticalTorqueSensor(config),
                        CalibrationProcedure(polynomial_degree=degree)).calibration
        sensor = OpticalTorqueSensor(config, cal)
        errors[degree] = np.max(np.abs(sensor.read(torque).torque_nm - torque))
    span = 2.0 * config.range_nm
    assert 0.02 * span < errors[1] < 0.03 * span          # the paper's line: ~2.5 % of span
    assert errors[5] < 0.002 * span                       # degree 5: < 0.2 % of span


def test_yaml_round_trip(tmp_path):
    results = [calibrate(OpticalTorqueSensor(c), CalibrationProcedure(polynomial_degree=3))
               for c in paper_sensor_configs()]
    path = write_calibration_yaml(tmp_path / 'torque_calibration.yaml',
                                  [r.calibration for r in results])
    raw = yaml.safe_load(path.read_text())
    assert [j['name'] for j in raw['joints']] == ['J1', 'J2', 'J3', 'J4']
    loaded = read_calibration_yaml(path)
    for original, back in zip((r.calibration for r in results), loaded):
        assert back == original
    volts = np.linspace(2.5, 7.5, 11)
    np.testing.assert_allclose(loaded[2].torque(volts), results[2].calibration.torque(volts))


def test_malformed_yaml_is_refused(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('joints:\n  - name: J1\n    offset_v: 5.0\n')
    with pytest.raises(ValueError, match='gain_v_per_nm'):
        read_calibration_yaml(path)
    path.write_text('- 1\n- 2\n')
    with pytest.raises(ValueError):
        read_calibration_yaml(path)
    cal = TorqueCalibration('J1', 0.2, 5.0).to_dict()
    path.write_text(yaml.safe_dump({'joints': [cal, cal]}))
    with pytest.raises(ValueError, match='duplicate'):
        read_calibration_yaml(path)
    with pytest.raises(ValueError):
        TorqueCalibration('J1', 0.0, 5.0)


def test_fig2b_data_and_png(tmp_path):
    result = calibrate(OpticalTorqueSensor(paper_sensor_configs()[3]))
    data = calibration_plot_data(result)
    assert data['torque_nm'].shape == data['voltage_v'].shape == (21,)
    cal = result.calibration
    np.testing.assert_allclose(data['fit_voltage_v'],
                               cal.offset_v + cal.gain_v_per_nm * data['fit_torque_nm'])
    assert 2.0 < data['voltage_v'].min() < 3.0 and 7.0 < data['voltage_v'].max() < 8.0
    path = plot_calibration([result], tmp_path / 'fig2b.png')
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
