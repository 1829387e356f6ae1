"""The torque_sensors node's pure pieces: vectorised reading, sensor array from its parameters,
and the shipped calibration written by `tactile-arm calibrate torque-sensors`."""

import json
from pathlib import Path

import numpy as np
import pytest

from tactile_arm.cli.calibrate import calibrate_torque_sensors
from tactile_arm.cli.main import main as cli_main
from tactile_arm.params import defaults
from tactile_arm.torque.calibration import read_calibration_yaml, write_calibration_yaml
from tactile_arm.torque.node_config import sensor_array, TORQUE_SENSORS_PARAMS
from tactile_arm.torque.optical_sensor import PAPER_RANGES_NM, PAPER_RESOLUTIONS_NM
from tactile_arm.torque.vector_reader import VectorReader

ROOT = Path(__file__).resolve().parents[2]
VALUES = defaults(TORQUE_SENSORS_PARAMS)


def test_vector_reader_gives_the_arrays_readings_number_for_number():
    reference, fast = sensor_array(VALUES), VectorReader(sensor_array(VALUES))
    rng = np.random.default_rng(5)
    for _ in range(500):
        tau = rng.uniform(-16.0, 16.0, 4)               # inside and beyond the ranges
        a, b = reference.read(tau), fast.read(tau)
        np.testing.assert_array_equal(a.torque_nm, b.torque_nm)
        np.testing.assert_array_equal(a.adc_code, b.adc_code)
        np.testing.assert_array_equal(a.saturated, b.saturated)
    with pytest.raises(ValueError, match='finite'):
        fast.read([np.nan, 0.0, 0.0, 0.0])


def test_calibrated_sensors_read_the_load_within_a_few_resolutions():
    fast = VectorReader(sensor_array(VALUES))
    for load in ([5.5, 0.0, 0.0, 1.1], [-9.0, 7.0, 3.0, -3.0]):
        readings = np.array([fast.read(load).torque_nm for _ in range(200)])
        bias = np.abs(readings.mean(axis=0) - load)
        assert np.all(bias < 3.0 * np.array(PAPER_RESOLUTIONS_NM)), bias
    assert fast.read([13.0, 0.0, 0.0, 0.0]).saturated.tolist() == [True, False, False, False]


def test_sensor_array_refuses_a_calibration_without_a_joint(tmp_path):
    calibrations = read_calibration_yaml(ROOT / 'config' / 'torque_calibration.yaml')
    path = write_calibration_yaml(tmp_path / 'three.yaml', calibrations[:3])
    with pytest.raises(ValueError, match='no entry'):
        sensor_array({**VALUES, 'calibration_file': str(path)})
    with pytest.raises(ValueError, match='joint names'):
        sensor_array({**VALUES, 'joints': 'a,b'})


def test_shipped_calibration_is_what_the_command_writes():
    shipped = read_calibration_yaml(ROOT / 'config' / 'torque_calibration.yaml')
    fresh = [r.calibration for r in calibrate_torque_sensors()]
    assert [c.name for c in shipped] == ['shoulder_pitch', 'shoulder_roll', 'upper_arm_yaw',
                                         'elbow']
    for a, b in zip(shipped, fresh):
        assert a.gain_v_per_nm == pytest.approx(b.gain_v_per_nm, rel=1e-12)
        np.testing.assert_allclose(a.correction, b.correction, rtol=1e-9, atol=1e-15)
        assert len(a.correction) == 6                                     # degree 5


def test_calibrate_command_writes_yaml_plot_and_json(tmp_path):
    out, plot, figures = tmp_path / 'cal.yaml', tmp_path / 'fig2b.png', tmp_path / 'cal.json'
    code = cli_main(['calibrate', 'torque-sensors', '--out', str(out), '--plot', str(plot),
                     '--json', str(figures)])
    assert code == 0
    assert plot.stat().st_size > 10_000
    joints = json.loads(figures.read_text())['joints']
    assert [j['name'] for j in joints][0] == 'shoulder_pitch'
    for j, res, rng in zip(joints, PAPER_RESOLUTIONS_NM, PAPER_RANGES_NM):
        assert j['nonlinearity_pct_fs'] == pytest.approx(2.5, abs=0.1)      # paper Sec. 2
        assert j['resolution_Nm'] == pytest.approx(res, rel=0.01)
    assert [c.range_nm for c in read_calibration_yaml(out)] == list(PAPER_RANGES_NM)
