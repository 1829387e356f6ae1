"""Collision-handling control (paper 001, Sec. III, IV-C): pure numpy, no rclpy.

- :mod:`.admittance`: the kinematic admittance of Eqs. 3, 4, 6 (``AdmittanceRule``).
- :mod:`.strategies`: ``reactive`` / ``stop`` / ``none`` behind one interface.
- :mod:`.momentum_observer`: the tau-observer for the stiff link.
- :mod:`.teleop_profiles`: scripted operator joint-velocity profiles (qd_c) from YAML.
"""

from tactile_arm.control.admittance import AdmittanceConfig, AdmittanceRule
from tactile_arm.control.common import (
    CollisionStrategy, ContactInput, ControlOutput, Mode)
from tactile_arm.control.momentum_observer import (
    MomentumObserver, MomentumObserverConfig, ObserverOutput)
from tactile_arm.control.strategies import (
    ControlStopStrategy, make_strategy, PassThroughStrategy, STRATEGY_NAMES)
from tactile_arm.control.teleop_profiles import (
    constant_speed, load_profile, profile_from_dict, profile_from_yaml, VelocityProfile)

__all__ = [
    'AdmittanceConfig', 'AdmittanceRule', 'CollisionStrategy', 'ContactInput', 'ControlOutput',
    'ControlStopStrategy', 'Mode', 'MomentumObserver', 'MomentumObserverConfig',
    'ObserverOutput', 'PassThroughStrategy', 'STRATEGY_NAMES', 'VelocityProfile',
    'constant_speed', 'load_profile', 'make_strategy', 'profile_from_dict', 'profile_from_yaml',
]
