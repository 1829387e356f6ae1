"""The paper's collision experiments (Table I, Fig. 6a/6b, Fig. 8) as batch sweeps.

Each sweep is a list of conditions; each condition runs ``trials`` trials with different camera
noise seeds (``run_trial``), in parallel worker processes, and is reported as a row with the
mean and standard deviation of the paper's metrics. ``write_outputs`` writes the JSON rows, a
Markdown report with the paper's numbers side by side, and PNG plots.
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
import json
import math
import multiprocessing
from pathlib import Path
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from tactile_arm.experiments.collision import (
    match_observer_threshold, run_trial, TrialConfig, TrialResult)
from tactile_arm.metrics.collision import aggregate

# Paper 001, Table I (soft reactive, c = 5): speed -> (reactive ms, recovery ms, peak N), mean/std
PAPER_TABLE1 = {
    0.1: ((62.0, 16.2), (820.0, 40.0), (1.00, 0.09)),
    0.2: ((54.0, 29.9), (860.0, 49.0), (1.14, 0.16)),
    0.3: ((72.0, 21.4), (780.0, 40.0), (1.42, 0.26)),
    0.4: ((64.8, 17.3), (640.0, 49.0), (1.66, 0.54)),
}
PAPER_STIFF_PEAK_02 = 60.0      # N, stiff reactive at 0.2 rad/s (Sec. IV-C: "around 60 N")
PAPER_SOFT_PEAK_02 = 1.1        # N, soft reactive at 0.2 rad/s ("approximately 1.1 N")
PAPER_SOFT_STIFF_RATIO = 54.0


@dataclass(frozen=True)
class Condition:
    link: str
    strategy: str
    speed: float
    damping: float = 5.0

    def trial(self, seed: int, base: TrialConfig) -> TrialConfig:
        return replace(base, link=self.link, strategy=self.strategy, speed=self.speed,
                       damping=self.damping, seed=seed)


def table1() -> List[Condition]:
    return [Condition('soft', 'reactive', s) for s in (0.1, 0.2, 0.3, 0.4)]


def damping_sweep() -> List[Condition]:
    return [Condition('soft', 'reactive', 0.2, c) for c in (1.0, 2.5, 5.0, 7.5, 10.0)]


def speed_sweep() -> List[Condition]:
    return [Condition('soft', 'reactive', s) for s in (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4)]


def compare() -> List[Condition]:
    return [Condition(link, strategy, s) for link in ('soft', 'stiff')
            for strategy in ('stop', 'reactive') for s in (0.1, 0.2, 0.3, 0.4)]


SWEEPS: Dict[str, Callable[[], List[Condition]]] = {
    'table1': table1, 'damping-sweep': damping_sweep, 'speed-sweep': speed_sweep,
    'compare': compare,
}


def _run(cfg: TrialConfig) -> TrialResult:
    return run_trial(cfg)


def run_sweep(conditions: Sequence[Condition], trials: int, base: TrialConfig,
              workers: int = 2, progress: bool = True) -> Dict[str, object]:
    """Run every condition's trials; returns {'rows': [...], 'results': {...}, 'timing': ...}."""
    jobs = [(ci, seed, c.trial(seed, base)) for ci, c in enumerate(conditions)
            for seed in range(trials)]
    results: Dict[int, List[TrialResult]] = {i: [] for i in range(len(conditions))}
    start = time.perf_counter()
    done = 0
    ctx = multiprocessing.get_context('fork')
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = [(ci, pool.submit(_run, cfg)) for ci, _, cfg in jobs]
            for ci, fut in futures:
                results[ci].append(fut.result())
                done += 1
                if progress:
                    _progress(done, len(jobs), start)
    else:
        for ci, _, cfg in jobs:
            results[ci].append(_run(cfg))
            done += 1
            if progress:
                _progress(done, len(jobs), start)
    wall = time.perf_counter() - start
    sim_time = sum(r.config.duration for rs in results.values() for r in rs)
    rows = [condition_row(conditions[i], results[i]) for i in range(len(conditions))]
    return {'rows': rows, 'results': results,
            'timing': {'wall_s': wall, 'sim_s': sim_time, 'real_time_factor': sim_time / wall,
                       'workers': workers, 'trials': len(jobs)}}


def calibrate_stiff_observer(base: TrialConfig, trials: int = 3,
                             speed: float = 0.2) -> Dict[str, float]:
    """Sec. IV-C: set the stiff link's tau-observer threshold so that its reactive time at
    ``speed`` matches the soft link's (the mean over ``trials`` soft reactive trials)."""
    soft = [run_trial(replace(base, link='soft', strategy='reactive', speed=speed, seed=s))
            for s in range(trials)]
    times = [r.metrics.reactive_time * 1e3 for r in soft if r.metrics.reacted]
    target = float(np.mean(times)) if times else 60.0
    threshold, got = match_observer_threshold(target, base, speed=speed)
    return {'soft_reactive_time_ms': target, 'observer_threshold_Nm': threshold,
            'stiff_reactive_time_ms': got, 'speed_rad_s': speed}


def _progress(done: int, total: int, start: float) -> None:
    width = 30
    filled = int(width * done / total)
    elapsed = time.perf_counter() - start
    eta = elapsed / done * (total - done)
    sys.stderr.write(f'\r[{"#" * filled}{"." * (width - filled)}] {done}/{total} trials, '
                     f'{elapsed:5.1f} s, eta {eta:5.1f} s')
    if done == total:
        sys.stderr.write('\n')
    sys.stderr.flush()


def condition_row(cond: Condition, results: Sequence[TrialResult]) -> Dict[str, object]:
    def stat(values, scale=1.0):
        vals = [v * scale for v in values if math.isfinite(v)]
        out = aggregate(vals) if vals else {'mean': None, 'std': None}
        return {'mean': out['mean'], 'std': out['std'], 'n': len(vals)}

    ms = [r.metrics for r in results]
    stopped = [r.protective_stop for r in results]
    peaks = [m.peak_impact_force for m, s in zip(ms, stopped) if not s]
    return {
        'speed_rad_s': cond.speed, 'damping': cond.damping, 'link': cond.link,
        'strategy': cond.strategy, 'trials': len(results),
        'protective_stop': bool(any(stopped)),
        'protective_stop_trials': int(sum(stopped)),
        'reactive_time_ms': stat([m.reactive_time for m in ms], 1e3),
        'recovery_time_ms': stat([m.recovery_time for m in ms], 1e3),
        'recovery_to_release_ms': stat([r.metrics_release.recovery_time for r in results
                                        if r.metrics_release is not None], 1e3),
        'peak_force_N': stat(peaks),
        'recovered_trials': int(sum(m.recovered for m in ms)),
    }


def _fmt(stat: Dict[str, Optional[float]], digits: int = 1) -> str:
    if stat.get('mean') is None:
        return 'n/a'
    std = stat.get('std')
    return f'{stat["mean"]:.{digits}f} ± {std:.{digits}f}' if std is not None else \
        f'{stat["mean"]:.{digits}f}'


def report_markdown(name: str, sweep: Dict[str, object], base: TrialConfig) -> str:
    rows = sweep['rows']
    timing = sweep['timing']
    lines = [f'# tactile-arm experiment {name}', '',
             f'{timing["trials"]} trials, {timing["sim_s"]:.1f} s of sim time in '
             f'{timing["wall_s"]:.1f} s wall ({timing["real_time_factor"]:.2f}x real time, '
             f'{timing["workers"]} workers). Trial set-up: {base.duration} s per trial, control '
             f'{base.control_rate_hz:g} Hz, camera {base.camera_rate_hz:g} Hz, sensing latency '
             f'{base.sensing_latency_s * 1e3:g} ms, eps_c {_eps_c(base):.3g} N, '
             f'M = {base.inertia}.', '']
    if name in ('table1', 'speed-sweep'):
        lines += ['| speed (rad/s) | reactive time (ms) sim | paper | recovery time (ms) sim '
                  '(to 0.05 N / to the release force) | paper | peak force (N) sim | paper |',
                  '|---|---|---|---|---|---|---|']
        for r in rows:
            p = PAPER_TABLE1.get(r['speed_rad_s'])
            pr = [f'{a:.1f} ± {b:.1f}' for a, b in p] if p else ['—'] * 3
            lines.append(f'| {r["speed_rad_s"]} | {_fmt(r["reactive_time_ms"])} | {pr[0]} | '
                         f'{_fmt(r["recovery_time_ms"])} / '
                         f'{_fmt(r["recovery_to_release_ms"])} | {pr[1]} | '
                         f'{_fmt(r["peak_force_N"], 2)} | {pr[2]} |')
    else:
        lines += ['| link | strategy | speed (rad/s) | damping | reactive time (ms) | '
                  'recovery time (ms) | peak force (N) | protective stop |',
                  '|---|---|---|---|---|---|---|---|']
        for r in rows:
            lines.append(f'| {r["link"]} | {r["strategy"]} | {r["speed_rad_s"]} | '
                         f'{r["damping"]} | {_fmt(r["reactive_time_ms"])} | '
                         f'{_fmt(r["recovery_time_ms"])} | {_fmt(r["peak_force_N"], 2)} | '
                         f'{r["protective_stop_trials"]}/{r["trials"]} |')
    if 'observer' in sweep:
        o = sweep['observer']
        lines += ['', f'Stiff link: tau-observer threshold {o["observer_threshold_Nm"]:.2f} N m '
                  f'on joint 1, set so that its reactive time at {o["speed_rad_s"]} rad/s '
                  f'({o["stiff_reactive_time_ms"]:.0f} ms) matches the soft link\'s '
                  f'({o["soft_reactive_time_ms"]:.0f} ms), as Sec. IV-C did with c.']
    if name == 'compare':
        soft = _find(rows, 'soft', 'reactive', 0.2)
        stiff = _find(rows, 'stiff', 'reactive', 0.2)
        if soft and stiff and soft['peak_force_N']['mean'] and stiff['peak_force_N']['mean']:
            ratio = stiff['peak_force_N']['mean'] / soft['peak_force_N']['mean']
            lines += ['', f'Stiff / soft reactive peak force at 0.2 rad/s: {ratio:.1f}x '
                      f'(paper: about {PAPER_SOFT_STIFF_RATIO:.0f}x, {PAPER_STIFF_PEAK_02:.0f} N '
                      f'vs {PAPER_SOFT_PEAK_02} N).']
    return '\n'.join(lines) + '\n'


def _eps_c(base: TrialConfig) -> float:
    if base.eps_c is not None:
        return base.eps_c
    from tactile_arm.experiments.collision import taclink_settings
    return taclink_settings().contact_force_threshold_N


def _find(rows, link, strategy, speed):
    for r in rows:
        if r['link'] == link and r['strategy'] == strategy and abs(r['speed_rad_s'] - speed) \
                < 1e-9:
            return r
    return None


def plot_trials(results: Dict[int, List[TrialResult]], conditions: Sequence[Condition],
                path: Path) -> None:
    """Fig. 7-like: gauge/estimated force and commanded/actual joint-1 velocity, trial 0."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, (ax_f, ax_v) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, cond in enumerate(conditions):
        r = results[i][0]
        label = f'{cond.link} {cond.strategy} {cond.speed} rad/s c={cond.damping}'
        line, = ax_f.plot(r.t, r.gauge_force, label=label)
        ax_f.plot(r.t, r.estimated_force, '--', color=line.get_color(), alpha=0.6)
        ax_v.plot(r.t, r.commanded_velocity, color=line.get_color())
        ax_v.plot(r.t, r.actual_velocity, ':', color=line.get_color())
    ax_f.set_ylabel('force (N): gauge —, estimate - -')
    ax_v.set_ylabel('joint 1 (rad/s): command —, actual ···')
    ax_v.set_xlabel('time (s)')
    ax_f.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_bars(rows: Sequence[Dict[str, object]], path: Path) -> None:
    """Fig. 8-like bars of the peak force per condition (log scale)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4))
    labels, means, stds, colours = [], [], [], []
    for r in rows:
        labels.append(f'{r["link"]}\n{r["strategy"]}\n{r["speed_rad_s"]}')
        stopped = r['protective_stop']
        means.append(r['peak_force_N']['mean'] or 0.0)
        stds.append(r['peak_force_N']['std'] or 0.0)
        colours.append('grey' if stopped else ('tab:blue' if r['link'] == 'soft' else
                                               'tab:red'))
    ax.bar(range(len(rows)), means, yerr=stds, color=colours)
    ax.set_xticks(range(len(rows)), labels, fontsize=6)
    ax.set_yscale('log')
    ax.set_ylabel('peak impact force (N); grey: protective stop')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(name: str, sweep: Dict[str, object], conditions: Sequence[Condition],
                  base: TrialConfig, json_path: Optional[str], out_dir: Optional[str]) -> None:
    doc = {'experiment': name, 'rows': sweep['rows'], 'timing': sweep['timing'],
           'observer': sweep.get('observer'),
           'trial_config': {k: v for k, v in asdict(base).items() if k != 'world'},
           'world_config': asdict(base.world)}
    if json_path:
        Path(json_path).write_text(json.dumps(doc, indent=2, default=_json_default))
    if out_dir:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / f'{name}.md').write_text(report_markdown(name, sweep, base))
        (out / f'{name}.json').write_text(json.dumps(doc, indent=2, default=_json_default))
        plot_trials(sweep['results'], conditions, out / f'{name}_time.png')
        plot_bars(sweep['rows'], out / f'{name}_peaks.png')


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)
