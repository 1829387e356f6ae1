"""The taxel-skin / torque-sensor / force-estimator chain in one process, over ``ArmWorld``.

The batch twin of the node graph of ``launch/whole_arm_4dof.launch.yaml``: the same algorithm
modules in the same order and at the same rates as the nodes, so a batch run and a graph run
of one scenario agree (DESIGN.md, "Modes"):

- ``arm_driver``: ``ArmWorld.step`` at 1 kHz; the patch contacts every 2 ms (500 Hz).
- ``torque_sensors``: ``TorqueSensorArray`` (``VectorReader``) with the calibration YAML
  (``config/torque_calibration.yaml`` by default).
- ``taxel_skin``: every 10 ms (100 Hz) one image per patch from the latest patch contacts
  (``PatchSkin``: cylinder -> patch mm -> ``TaxelArray``).
- ``force_estimator``: on each set of images, with the latest torques and joint state
  (``TaxelContactEstimator``), the acceleration filter fed at 1 kHz.
"""

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np

from tactile_arm.estimation.acceleration import AccelerationConfig, AccelerationEstimator
from tactile_arm.estimation.arm_model import ArmModel
from tactile_arm.estimation.taxel_path import (
    TaxelContactEstimator, TaxelEstimate, TaxelPathConfig)
from tactile_arm.sim.world import ArmWorld, WorldConfig
from tactile_arm.skin.surface import CylinderPatch, PatchSkin
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig
from tactile_arm.torque.calibration import read_calibration_yaml, TorqueCalibration
from tactile_arm.torque.optical_sensor import paper_sensor_configs, TorqueSensorArray
from tactile_arm.torque.vector_reader import VectorReader

SCENARIO = 'whole_arm_4dof'


def default_calibrations(path: Optional[str | Path] = None) -> list[TorqueCalibration]:
    """The calibration the ``torque_sensors`` node loads (the shipped YAML unless ``path``)."""
    from tactile_arm.resources import config_path
    return read_calibration_yaml(path if path else config_path('torque_calibration.yaml'))


@dataclass(frozen=True)
class PipelineConfig:
    """Rates and models of the chain (the nodes' defaults)."""

    skin_rate_hz: float = 100.0           # taxel_skin rate
    contacts_rate_hz: float = 500.0       # arm_driver sensor_rate_hz
    taxels: TaxelArrayConfig = TaxelArrayConfig()
    estimator: TaxelPathConfig = TaxelPathConfig()
    acceleration: AccelerationConfig = AccelerationConfig()
    torque_seed: int = 1                  # the torque_sensors node's default seed
    calibration_file: str = ''            # '' = config/torque_calibration.yaml


@dataclass
class PipelineSample:
    """What the chain produced at one skin frame, with the ground truth of that instant."""

    t: float
    estimate: TaxelEstimate
    images: Dict[str, np.ndarray]
    q: np.ndarray
    qd: np.ndarray
    tau_measured: np.ndarray
    tau_load: np.ndarray                  # the true joint loads the sensors transduced
    force_true: np.ndarray                # total contact force on the arm, world
    point_true: np.ndarray                # its force-weighted centre, world
    patch_true: str                       # patch of the strongest true contact ('' if none)


class WholeArmPipeline:
    """Steps an ``ArmWorld`` and runs the sensor and estimator models at the nodes' rates."""

    def __init__(self, config: PipelineConfig = PipelineConfig(),
                 world: Optional[ArmWorld] = None,
                 calibrations: Optional[Sequence[TorqueCalibration]] = None) -> None:
        self.config = config
        self.world = world if world is not None else ArmWorld(WorldConfig(scenario=SCENARIO))
        spec = self.world.spec
        self.joints = tuple(spec.joints)
        self.patches = tuple(spec.patches)
        if calibrations is None:
            calibrations = default_calibrations(config.calibration_file or None)
        self.sensors = VectorReader(TorqueSensorArray(
            paper_sensor_configs(self.joints, config.torque_seed), list(calibrations)))
        arm = ArmModel(self.world.model, self.joints, self.patches)
        self.estimator = TaxelContactEstimator(arm, config.estimator)
        self.skins = {}
        for i, p in enumerate(self.patches):
            geometry = CylinderPatch.for_array(p, arm.placements[p].radius_m, config.taxels)
            taxels = dataclasses.replace(config.taxels, seed=(config.taxels.seed or 0) + i)
            self.skins[p] = PatchSkin(geometry, TaxelArray(taxels))
        self.accel = AccelerationEstimator(len(self.joints), config.acceleration)
        dt = self.world.model.opt.timestep
        self.skin_every = max(1, round(1.0 / (config.skin_rate_hz * dt)))
        contacts_every = max(1, round(1.0 / (config.contacts_rate_hz * dt)))
        if self.skin_every % contacts_every:
            raise ValueError('the skin rate must divide the contacts rate')
        self.steps = 0
        self._contacts = {p: (np.zeros((0, 3)), np.zeros((0, 3))) for p in self.patches}
        self.tau_measured = np.zeros(len(self.joints))

    def step(self) -> Optional[PipelineSample]:
        """One physics step and what the sensors and the estimator do at it.

        The driver sends contacts every 2 ms and the skin uses the latest at each 10 ms frame:
        those of the frame's own step, so they are computed only there. The torque sensors
        read every joint state in the graph and the estimator uses the latest reading; here the
        sensors read only at the frames (each reading has its own noise draw, so the estimates
        have the same statistics).
        """
        w = self.world
        w.step()
        self.steps += 1
        t = w.time
        if self.accel.enabled:
            self.accel.update(t, w.joint_velocities())
        if self.steps % self.skin_every:
            return None
        q, qd, load = w.joint_positions(), w.joint_velocities(), w.joint_loads()
        self.tau_measured = self.sensors.read(load).torque_nm        # torque_sensors
        self._contacts = {p: w.patch_contacts(p) for p in self.patches}   # arm_driver
        images = {p: self.skins[p].image(*self._contacts[p]) for p in self.patches}
        estimate = self.estimator.update(images, q, qd, self.tau_measured,
                                         self.accel.qdd if self.accel.enabled else None)
        force, point = w.contact_summary()
        return PipelineSample(t=t, estimate=estimate, images=images, q=q, qd=qd,
                              tau_measured=self.tau_measured.copy(), tau_load=load,
                              force_true=force, point_true=point,
                              patch_true=self._true_patch())

    def _true_patch(self) -> str:
        best, patch = 0.0, ''
        for p in self.patches:
            pts, forces = self._contacts[p]
            if len(forces):
                f = float(np.linalg.norm(forces.sum(axis=0)))
                if f > best:
                    best, patch = f, p
        return patch
