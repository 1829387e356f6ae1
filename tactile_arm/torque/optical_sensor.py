"""Optical joint torque sensor: torque -> photo-interrupter voltage -> ADC -> torque (paper 000).

The paper (Sec. 2, Fig. 2): a spring member between the harmonic drive and the joint's driven
shaft; an RPI-121 photo-interrupter (PI) measures the spring's deflection; the output voltage
is nearly linear in torque (Fig. 2b, elbow: about 2-8 V over -4..4 N m) with a non-linearity of
2.5 % FS from the best-fit line. Ranges +-12.5, +-10.5, +-4.5, +-4.5 N m (joints 1, 2, 3, 4) and
resolutions 10.77, 9.02, 4.31, 4.31 mN m.

ADC bits: what the paper's numbers say
--------------------------------------
If the resolution were the range split into 2^N codes, ``2 R / res = 2^N`` would give
N = log2(25 / 0.01077) = 11.18, log2(21 / 0.00902) = 11.18 and log2(9 / 0.00431) = 11.03: no
integer, and different per joint. The numbers are instead consistent with one **12-bit ADC over
0-10 V** (LSB = 10 / 4096 = 2.441 mV) and a sensitivity per sensor: the best-fit gain
``k = LSB / res`` is 0.2267, 0.2707 and 0.5665 V/(N m), a swing of ``2 R k`` = 5.67, 5.68 and
5.10 V over the range (2321, 2328 and 2088 of the 4096 codes), centred on 5 V. For the elbow
that is 2.45-7.55 V over +-4.5 N m, as Fig. 2b shows. So: 12 bits, 0-10 V, 5 V at zero torque
(the 12 bits and 10 V are our inference; the 5 V offset is read off Fig. 2b).

Transfer curve
--------------
``U(tau) = U0 + A tanh(b tau / R)``: a PI's output is S-shaped in the shutter's position, so the
curve is linear near zero and flattens beyond the range (a soft saturation). ``b`` is solved so
that the maximum deviation from the least-squares line is ``nonlinearity_pct_fs`` of the line's
output span, for a calibration at ``design_points`` = 21 evenly spaced loads over [-R, R] (the
default procedure in ``calibration.py``; 2.5 % gives b = 0.72), and ``A`` so that that line's
slope is ``k``. The figure depends on the loads: the same curve gives 2.9 % FS on a dense grid
and 2.0 % with 9 loads, because the least-squares line moves. ``U`` tends to ``U0 +- A`` for
large loads, inside the ADC's 0-10 V (J1: 0.75-9.25 V at 3x the range).

Consequence for the estimator: the curve's slope at zero torque is 1.11 times the best-fit
line's (b / m, with m the best-fit slope of tanh(b u) on the 21 loads), so the paper's line
calibration reads small torques about 11 % high and its error reaches 2.5 % of the span at the
ends. A polynomial correction of degree 5
(``CalibrationProcedure(polynomial_degree=5)``) brings the error below 0.1 % of the span.

Noise (assumption): Gaussian, 1 mV rms on the voltage (0.4 LSB), from a seeded Generator.
Saturation is flagged when the calibrated torque is outside +-range or the ADC code is at a rail.
"""

from dataclasses import dataclass
import math

import numpy as np

from tactile_arm.torque.calibration import TorqueCalibration

# Paper Sec. 2: ranges (N m) and resolutions (N m) of joints 1..4.
PAPER_RANGES_NM = (12.5, 10.5, 4.5, 4.5)
PAPER_RESOLUTIONS_NM = (10.77e-3, 9.02e-3, 4.31e-3, 4.31e-3)


@dataclass(frozen=True)
class OpticalTorqueSensorConfig:
    """One sensor; defaults are the elbow's (joint 4)."""

    name: str = 'J4'
    range_nm: float = 4.5                 # paper Sec. 2
    resolution_nm: float = 4.31e-3        # paper Sec. 2 (sets the gain: LSB / resolution)
    nonlinearity_pct_fs: float = 2.5      # paper Sec. 2, of the full-scale output span
    adc_bits: int = 12                    # inferred, see the module docstring
    adc_vref_v: float = 10.0              # inferred ADC input range 0..vref
    zero_voltage_v: float = 5.0           # read off Fig. 2b
    noise_std_v: float = 1.0e-3           # assumption
    design_points: int = 21               # calibration loads the figures refer to (see below)
    seed: int | None = 0

    def __post_init__(self) -> None:
        if not (self.range_nm > 0.0 and self.resolution_nm > 0.0):
            raise ValueError(f'{self.name}: range_nm and resolution_nm must be > 0')
        if not 0.0 <= self.nonlinearity_pct_fs < 20.0:
            raise ValueError(f'{self.name}: nonlinearity_pct_fs must be in [0, 20)')
        if not 2 <= self.adc_bits <= 24 or not self.adc_vref_v > 0.0:
            raise ValueError(f'{self.name}: need 2 <= adc_bits <= 24 and adc_vref_v > 0')
        if not 0.0 < self.zero_voltage_v < self.adc_vref_v:
            raise ValueError(f'{self.name}: zero_voltage_v must be inside (0, adc_vref_v)')
        if not self.noise_std_v >= 0.0:
            raise ValueError(f'{self.name}: noise_std_v must be >= 0')
        if self.design_points < 3:
            raise ValueError(f'{self.name}: design_points must be >= 3')
        lsb = self.adc_vref_v / (1 << self.adc_bits)
        swing = 2.0 * self.range_nm * lsb / self.resolution_nm
        if swing >= self.adc_vref_v:
            raise ValueError(f'{self.name}: the range needs a {swing:.2f} V swing, more than '
                             f'the {self.adc_vref_v} V of the ADC')


def paper_sensor_configs(names: tuple[str, ...] = ('J1', 'J2', 'J3', 'J4'),
                         seed: int = 0) -> tuple[OpticalTorqueSensorConfig, ...]:
    """The four sensors of the paper (Sec. 2), each with its own noise seed."""
    if len(names) != len(PAPER_RANGES_NM):
        raise ValueError(f'need {len(PAPER_RANGES_NM)} joint names')
    rows = zip(names, PAPER_RANGES_NM, PAPER_RESOLUTIONS_NM)
    return tuple(OpticalTorqueSensorConfig(name=n, range_nm=r, resolution_nm=res, seed=seed + i)
                 for i, (n, r, res) in enumerate(rows))


def _line_fit_tanh(b: float, n_points: int) -> tuple[float, float]:
    """Best-fit slope m of tanh(b u) at n evenly spaced u in [-1, 1]; max deviation / (2 m)."""
    u = np.linspace(-1.0, 1.0, n_points)  # normalised torque tau / R
    y = np.tanh(b * u)
    m = float(np.dot(u, y) / np.dot(u, u))  # the offset is 0 by symmetry
    return m, float(np.max(np.abs(y - m * u))) / (2.0 * m)


def tanh_shape_for_nonlinearity(nonlinearity_pct_fs: float, n_points: int = 21) -> float:
    """Shape ``b`` of ``tanh(b tau / R)`` with the given non-linearity at n loads (bisection)."""
    target = nonlinearity_pct_fs / 100.0
    if target <= 0.0:
        return 0.0
    lo, hi = 1e-6, 20.0
    if _line_fit_tanh(hi, n_points)[1] < target:
        raise ValueError(f'non-linearity {nonlinearity_pct_fs} % FS is out of reach')
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _line_fit_tanh(mid, n_points)[1] < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class TorqueReading:
    """One reading (scalars or arrays of the input's shape)."""

    torque_nm: np.ndarray     # calibrated torque
    voltage_v: np.ndarray     # ADC voltage, code * LSB
    adc_code: np.ndarray      # int
    saturated: np.ndarray     # bool: outside +-range or at an ADC rail


class OpticalTorqueSensor:
    """Torque -> PI voltage (S-curve, noise) -> ADC -> calibrated torque."""

    def __init__(self, config: OpticalTorqueSensorConfig = OpticalTorqueSensorConfig(),
                 calibration: TorqueCalibration | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng(config.seed)
        self.lsb_v = config.adc_vref_v / (1 << config.adc_bits)
        self.max_code = (1 << config.adc_bits) - 1
        self.gain_v_per_nm = self.lsb_v / config.resolution_nm  # best-fit slope k
        self.shape = tanh_shape_for_nonlinearity(config.nonlinearity_pct_fs,
                                                 config.design_points)
        if self.shape > 0.0:
            m, _ = _line_fit_tanh(self.shape, config.design_points)
            self.amplitude_v = self.gain_v_per_nm * config.range_nm / m
        else:
            self.amplitude_v = math.inf
        self.calibration = calibration if calibration is not None else self.nominal_calibration()

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def range_nm(self) -> float:
        return self.config.range_nm

    def nominal_calibration(self) -> TorqueCalibration:
        """The design's best-fit line (what a noise-free calibration finds)."""
        return TorqueCalibration(
            name=self.config.name, gain_v_per_nm=self.gain_v_per_nm,
            offset_v=self.config.zero_voltage_v, range_nm=self.config.range_nm,
            resolution_nm=self.config.resolution_nm,
            nonlinearity_pct_fs=self.config.nonlinearity_pct_fs)

    def output_voltage(self, torque_nm: np.ndarray | float) -> np.ndarray:
        """Noise-free PI output voltage (V) at the joint torque (N m)."""
        tau = np.asarray(torque_nm, dtype=float)
        if self.shape == 0.0:
            return self.config.zero_voltage_v + self.gain_v_per_nm * tau
        return self.config.zero_voltage_v + self.amplitude_v * np.tanh(
            self.shape * tau / self.config.range_nm)

    def adc_code(self, voltage_v: np.ndarray | float) -> np.ndarray:
        """ADC conversion: nearest code, clipped to 0..2^bits - 1."""
        codes = np.rint(np.asarray(voltage_v, dtype=float) / self.lsb_v)
        return np.clip(codes, 0, self.max_code).astype(np.int64)

    def read_voltage(self, torque_nm: np.ndarray | float) -> np.ndarray:
        """Noisy, quantised voltage (V) at the torque: what the calibration records."""
        return self.adc_code(self._noisy_voltage(torque_nm)) * self.lsb_v

    def read(self, torque_nm: np.ndarray | float) -> TorqueReading:
        """One reading of the joint torque (N m), through voltage, ADC and calibration."""
        codes = self.adc_code(self._noisy_voltage(torque_nm))
        voltage = codes * self.lsb_v
        torque = self.calibration.torque(voltage)
        saturated = ((np.abs(torque) > self.config.range_nm) | (codes <= 0)
                     | (codes >= self.max_code))
        return TorqueReading(torque_nm=torque, voltage_v=voltage, adc_code=codes,
                             saturated=saturated)

    def _noisy_voltage(self, torque_nm: np.ndarray | float) -> np.ndarray:
        tau = np.asarray(torque_nm, dtype=float)
        if not np.all(np.isfinite(tau)):
            raise ValueError(f'{self.config.name}: torque must be finite')
        voltage = self.output_voltage(tau)
        if self.config.noise_std_v > 0.0:
            voltage = voltage + self.rng.normal(0.0, self.config.noise_std_v, voltage.shape)
        return voltage


class TorqueSensorArray:
    """One sensor per joint: ``read(tau)`` with ``tau`` of shape (n_joints,)."""

    def __init__(self, configs: tuple[OpticalTorqueSensorConfig, ...] = paper_sensor_configs(),
                 calibrations: list[TorqueCalibration] | None = None) -> None:
        by_name = {c.name: c for c in calibrations or ()}
        unknown = set(by_name) - {c.name for c in configs}
        if unknown:
            raise ValueError(f'calibrations for unknown joints {sorted(unknown)}')
        self.sensors = [OpticalTorqueSensor(c, by_name.get(c.name)) for c in configs]

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.sensors]

    def read(self, torque_nm: np.ndarray) -> TorqueReading:
        tau = np.asarray(torque_nm, dtype=float).reshape(-1)
        if tau.size != len(self.sensors):
            raise ValueError(f'expected {len(self.sensors)} torques, got {tau.size}')
        readings = [s.read(t) for s, t in zip(self.sensors, tau)]
        return TorqueReading(
            torque_nm=np.array([float(r.torque_nm) for r in readings]),
            voltage_v=np.array([float(r.voltage_v) for r in readings]),
            adc_code=np.array([int(r.adc_code) for r in readings], dtype=np.int64),
            saturated=np.array([bool(r.saturated) for r in readings]))
