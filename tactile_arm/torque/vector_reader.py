"""``TorqueSensorArray.read`` in one numpy pass over the joints (for the 1 kHz node).

``TorqueSensorArray.read`` calls each ``OpticalTorqueSensor`` in turn (about 120 us for four
joints); the ``torque_sensors`` node reads at the joint-state rate, 1 kHz. :class:`VectorReader`
computes the same reading from the same sensor objects with array operations: the same
S-curve, noise draws (one per sensor from the sensor's own generator, in joint order), ADC,
calibration polynomial (Horner's scheme, as ``numpy.polynomial.polynomial.polyval``) and
saturation flag, so its readings are identical to the array's, number for number (tested).
"""

import numpy as np

from tactile_arm.torque.optical_sensor import TorqueReading, TorqueSensorArray


class VectorReader:
    """Vectorised ``read`` of a ``TorqueSensorArray`` (shares its sensors and generators)."""

    def __init__(self, array: TorqueSensorArray) -> None:
        sensors = array.sensors
        self.sensors = sensors
        self.names = array.names
        self.zero_v = np.array([s.config.zero_voltage_v for s in sensors])
        self.range_nm = np.array([s.config.range_nm for s in sensors])
        self.noise_std_v = np.array([s.config.noise_std_v for s in sensors])
        self.linear = np.array([s.shape == 0.0 for s in sensors])
        self.shape = np.array([s.shape for s in sensors])
        self.amplitude_v = np.array([s.amplitude_v if s.shape else 0.0 for s in sensors])
        self.gain_v = np.array([s.gain_v_per_nm for s in sensors])
        self.lsb_v = np.array([s.lsb_v for s in sensors])
        self.max_code = np.array([s.max_code for s in sensors])
        self.cal_offset = np.array([s.calibration.offset_v for s in sensors])
        self.cal_gain = np.array([s.calibration.gain_v_per_nm for s in sensors])
        coeffs = [tuple(s.calibration.correction) or (0.0, 1.0) for s in sensors]
        degree = max(len(c) for c in coeffs)
        # Rows: ascending coefficients, padded with zeros at the top (Horner then gives the
        # same floating-point result as polyval on the unpadded row).
        self.coeffs = np.array([list(c) + [0.0] * (degree - len(c)) for c in coeffs])
        self.has_correction = np.array([bool(s.calibration.correction) for s in sensors])

    def read(self, torque_nm: np.ndarray) -> TorqueReading:
        tau = np.asarray(torque_nm, dtype=float).reshape(-1)
        if tau.size != len(self.sensors):
            raise ValueError(f'expected {len(self.sensors)} torques, got {tau.size}')
        if not np.all(np.isfinite(tau)):
            raise ValueError('torque must be finite')
        with np.errstate(invalid='ignore'):
            curve = self.zero_v + self.amplitude_v * np.tanh(self.shape * tau / self.range_nm)
        voltage = np.where(self.linear, self.zero_v + self.gain_v * tau, curve)
        noise = np.array([s.rng.normal(0.0, s.config.noise_std_v) if s.config.noise_std_v > 0.0
                          else 0.0 for s in self.sensors])
        voltage = voltage + noise
        codes = np.clip(np.rint(voltage / self.lsb_v), 0, self.max_code).astype(np.int64)
        voltage = codes * self.lsb_v
        line = (voltage - self.cal_offset) / self.cal_gain
        value = self.coeffs[:, -1] + line * 0.0
        for k in range(self.coeffs.shape[1] - 2, -1, -1):
            value = self.coeffs[:, k] + value * line
        torque = np.where(self.has_correction, value, line)
        saturated = (np.abs(torque) > self.range_nm) | (codes <= 0) | (codes >= self.max_code)
        return TorqueReading(torque_nm=torque, voltage_v=voltage, adc_code=codes,
                             saturated=saturated)
