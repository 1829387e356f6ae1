"""One collision trial of paper 001 (Sec. IV-B/C) as a batch run over the algorithm modules.

The same modules as the node graph, called in-process (no DDS), so sweeps run faster than real
time: ArmWorld (MuJoCo, the UR-like velocity loop, the gauge) -> every camera period the
TacLink renderer and estimator on the skin node positions (soft link) or, on the stiff link, the
tau-observer on the measured joint torques -> the collision strategy (reactive admittance Eqs.
3-6, control stop, none) at the control rate -> the velocity command.

Phases as Fig. 7: the operator commands a constant joint-1 speed toward the fixture
(pre-collision), the contact is detected (collision), the strategy reacts (recovery).
"""

from dataclasses import dataclass, field, replace
import math
from typing import Dict, List, Optional, Tuple

import mujoco
import numpy as np

from tactile_arm.control.admittance import AdmittanceConfig
from tactile_arm.control.common import ContactInput, ENGAGED_MODES
from tactile_arm.control.momentum_observer import MomentumObserver, MomentumObserverConfig
from tactile_arm.control.strategies import make_strategy
from tactile_arm.metrics.collision import collision_metrics, CollisionMetrics
from tactile_arm.resources import config_path
from tactile_arm.sim.mjcf_gen import FIXTURE_OFFSET_RAD
from tactile_arm.sim.world import ArmWorld, WorldConfig

# Active skin region of the batch model: the rings and azimuths around the gauge fixture
# (docs/experiments.md: checked against the full skin).
BATCH_SKIN_REGION = (3, 13, 5, 18)


@dataclass(frozen=True)
class TrialConfig:
    """Everything that defines one trial; the sim's physical parameters are WorldConfig's."""

    link: str = 'soft'                 # soft TacLink or stiff pipe
    strategy: str = 'reactive'         # reactive | stop | none
    speed: float = 0.2                 # rad/s, joint 1 toward the fixture (theta_0 dot)
    damping: float = 5.0               # c of C = diag(c, 0, ...)
    inertia: float = 0.15              # M = diag(0.15, 0, ...)
    eps_c: Optional[float] = None      # N, Eq. 6; None: the TacLink's recognised force
                                       # (alpha_f x the on threshold, taclink_estimator.yaml)
    seed: int = 0                      # camera noise
    duration: float = 2.5              # s of sim time
    control_rate_hz: float = 500.0
    camera_rate_hz: float = 100.0
    sensing_latency_s: float = 0.01    # image -> estimate available (processing)
    observer_gain: float = 40.0        # 1/s, tau-observer (stiff link)
    observer_threshold_Nm: float = 1.0  # joint-1 residual threshold (stiff link)
    full_skin: bool = False            # True: all 384 nodes move (slow; for the check)
    approach_rad: Optional[float] = 0.02   # joint-1 travel to the first touch (None: 0.06)
    world: WorldConfig = field(default_factory=WorldConfig)


@dataclass
class TrialResult:
    config: TrialConfig
    t: np.ndarray
    gauge_force: np.ndarray           # N, |force on the gauge|
    estimated_force: np.ndarray       # N, f_c the controller saw (NaN: no estimate yet)
    commanded_velocity: np.ndarray    # rad/s, joint 1
    actual_velocity: np.ndarray       # rad/s, joint 1
    engaged: np.ndarray               # bool: the strategy reacting / stopped
    protective_stop: bool
    metrics: CollisionMetrics
    # the same metrics with "back to zero" read as "below the force at the TacLink's release
    # depth" (alpha_f x contact_off_threshold): the smallest contact the sensing can still see
    metrics_release: Optional[CollisionMetrics] = None
    timings: Dict[str, float] = field(default_factory=dict)


class _TacLinkSensing:
    """Renderer + estimator at the camera rate, the estimate delivered after a latency."""

    def __init__(self, world: ArmWorld, cfg: TrialConfig) -> None:
        from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer
        self.world = world
        settings = taclink_settings()
        from tactile_arm.taclink.estimator_config import build_estimator, load_cameras
        cameras = load_cameras(settings, config_path('taclink_estimator.yaml').parent)
        self.renderer = TacLinkRenderer(cameras=cameras, config=RenderConfig(seed=cfg.seed))
        # the force_estimator node's settings: alpha_f, on/off thresholds, depth model
        self.estimator = build_estimator(settings, config_path('taclink_estimator.yaml').parent,
                                         cameras=cameras)
        self.link_id = world.model.body('taclink').id
        self.pending: List[Tuple[float, Optional[Tuple[np.ndarray, np.ndarray, float]]]] = []
        self.latest: Optional[Tuple[np.ndarray, np.ndarray, float]] = None
        self.latency = cfg.sensing_latency_s

    def capture(self, t: float) -> None:
        images = self.renderer.render_nodes(self.world.skin_node_positions())
        est = self.estimator.estimate(images)
        result = None
        if est.ok and est.contacts:
            c = max(est.contacts, key=lambda k: k.force)
            rot = self.world.data.xmat[self.link_id].reshape(3, 3)
            pos = self.world.data.xpos[self.link_id]
            point = pos + rot @ np.asarray(c.location)
            force = rot @ np.asarray(c.force_vector)    # on the arm, inward along the normal
            result = (point, force, float(c.force))
        elif not est.ok:
            result = self.latest   # a faulty frame: keep the last estimate
        self.pending.append((t + self.latency, result))

    def estimate(self, t: float) -> Optional[Tuple[np.ndarray, np.ndarray, float]]:
        while self.pending and self.pending[0][0] <= t + 1e-12:
            self.latest = self.pending.pop(0)[1]
        return self.latest


class _ObserverSensing:
    """tau-observer on the measured joint torques (stiff link, Sec. IV-C)."""

    def __init__(self, world: ArmWorld, cfg: TrialConfig) -> None:
        n = world.n
        threshold = np.full(n, np.inf)
        threshold[0] = cfg.observer_threshold_Nm
        self.world = world
        self.observer = MomentumObserver(MomentumObserverConfig(
            gain=np.full(n, cfg.observer_gain), threshold=threshold))
        self._full_m = np.zeros((world.model.nv, world.model.nv))

    def update(self, dt: float) -> ContactInput:
        w = self.world
        m, d = w.model, w.data
        mujoco.mj_fullM(m, d, self._full_m)
        dofs = w.dof_adr
        mass = self._full_m[np.ix_(dofs, dofs)]
        # the model's torques: Coriolis/gravity bias and the joints' passive damping
        bias = d.qfrc_bias[dofs] - d.qfrc_passive[dofs]
        out = self.observer.update(w.joint_positions(), w.joint_velocities(), w.joint_loads(),
                                   dt, mass_matrix=mass, bias=bias)
        return out.as_contact_input(float(abs(out.residual[0]) / 0.5))


def taclink_settings():
    from tactile_arm.taclink.estimator_config import load_settings
    return load_settings(config_path('taclink_estimator.yaml'))


def _contact_jacobian(world: ArmWorld, point: np.ndarray) -> np.ndarray:
    m, d = world.model, world.data
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, None, point, m.body('taclink').id)
    return jacp[:, world.dof_adr]


def run_trial(cfg: TrialConfig) -> TrialResult:
    """Run one trial and compute the paper's metrics from the gauge force."""
    import time as _time
    wall0 = _time.perf_counter()
    region = None if (cfg.full_skin or cfg.link != 'soft') else BATCH_SKIN_REGION
    world = ArmWorld(replace(cfg.world, link=cfg.link, skin_active_region=region))
    n = world.n
    if cfg.approach_rad is not None:   # start close to the fixture (shorter pre-collision)
        # the seed also shifts the start by up to one camera period of travel, so that trials
        # meet the fixture at different phases of the camera frames (as real trials do)
        jitter = np.random.default_rng(cfg.seed).uniform(0.0, cfg.speed / cfg.camera_rate_hz)
        q = world.joint_positions()
        q[0] = FIXTURE_OFFSET_RAD - cfg.approach_rad - jitter
        world.set_joint_positions(q)
    eps_c = cfg.eps_c if cfg.eps_c is not None else \
        taclink_settings().contact_force_threshold_N
    adm = AdmittanceConfig.paper(n_joints=n, damping=cfg.damping, inertia=cfg.inertia,
                                 eps_c=eps_c)
    strategy = make_strategy(cfg.strategy, adm)
    dt = world.model.opt.timestep
    control_every = max(1, round(1.0 / (cfg.control_rate_hz * dt)))
    camera_every = max(1, round(1.0 / (cfg.camera_rate_hz * dt)))
    soft = cfg.link == 'soft'
    sensing = _TacLinkSensing(world, cfg) if soft else _ObserverSensing(world, cfg)
    qd_c = np.zeros(n)
    qd_c[0] = cfg.speed
    steps = int(round(cfg.duration / dt))
    rows = []
    command = qd_c.copy()
    out = None
    t_sense = 0.0
    for k in range(steps):
        t = world.time
        if soft and k % camera_every == 0:
            t0 = _time.perf_counter()
            sensing.capture(t)
            t_sense += _time.perf_counter() - t0
        if k % control_every == 0:
            if soft:
                est = sensing.estimate(t)
                contact = (ContactInput.from_wrench(est[1], _contact_jacobian(world, est[0]),
                                                    contact_force=est[2])
                           if est is not None else ContactInput.none(n))
            else:
                contact = sensing.update(control_every * dt)
            out = strategy.update(world.joint_positions(), world.joint_velocities(), qd_c,
                                  contact, control_every * dt)
            command = out.joint_velocity
            world.command_velocity(command)
            rows.append((t, float(np.linalg.norm(world.gauge_force())), out.contact_force,
                         float(command[0]), float(world.joint_velocities()[0]),
                         out.mode in ENGAGED_MODES))
        world.step()
    arr = np.array(rows, dtype=float)
    metrics = collision_metrics(arr[:, 0], arr[:, 1], engaged=arr[:, 5].astype(bool))
    settings = taclink_settings()
    release_force = max(0.05, settings.alpha_f_N_per_m * settings.contact_off_threshold_m)
    metrics_release = collision_metrics(arr[:, 0], arr[:, 1], engaged=arr[:, 5].astype(bool),
                                        recovery_threshold=release_force)
    wall = _time.perf_counter() - wall0
    return TrialResult(cfg, arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4],
                       arr[:, 5].astype(bool), world.protective_stop.count > 0, metrics,
                       metrics_release,
                       {'wall_s': wall, 'sensing_s': t_sense,
                        'real_time_factor': cfg.duration / wall, 'release_force_N':
                        release_force})


def trial_summary(result: TrialResult) -> Dict[str, float]:
    m = result.metrics
    return {'reactive_time_ms': m.reactive_time * 1e3, 'recovery_time_ms': m.recovery_time * 1e3,
            'peak_force_N': m.peak_impact_force, 'protective_stop': result.protective_stop,
            'collided': m.collided}


def match_observer_threshold(target_reactive_ms: float, base: TrialConfig,
                             speed: float = 0.2, lo: float = 0.05, hi: float = 40.0,
                             iterations: int = 14) -> Tuple[float, float]:
    """The tau-observer threshold whose stiff-link reactive time matches ``target_reactive_ms``
    (Sec. IV-C: the stiff controller was adjusted "so that the reaction time matched that
    observed with the soft counterpart"); bisection, returns (threshold N m, reactive ms)."""
    def reactive_ms(threshold: float) -> float:
        r = run_trial(replace(base, link='stiff', strategy='reactive', speed=speed,
                              observer_threshold_Nm=threshold))
        return r.metrics.reactive_time * 1e3 if r.metrics.reacted else math.inf

    best = (hi, reactive_ms(hi))
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        got = reactive_ms(mid)
        if abs(got - target_reactive_ms) < abs(best[1] - target_reactive_ms):
            best = (mid, got)
        if got < target_reactive_ms:
            lo = mid
        else:
            hi = mid
    return best
