"""Benchmarks and comparisons of the TacLink pipeline (not tests: they print figures).

* ``bench_render``: camera frames rendered per second (one camera, one core).
* ``bench_estimation``: frame pairs per second through detect + estimate (one core).
* ``compare_depth_models``: geometric inverse vs a learned map on the same held-out frames.
* ``train_depth_model``: fit a learned map on generated data (the first training set).

"One core": the process is pinned to one CPU and OpenCV to one thread while timing (both
restored afterwards). Rates are the median over chunks of the run, from the wall clock.
"""

from contextlib import contextmanager
import os
import time
from typing import Dict, Iterator, List, Optional, Tuple

import cv2
import numpy as np

from tactile_arm.taclink.camera import taclink_cameras
from tactile_arm.taclink.deformation import nodal_depths as indenter_depths
from tactile_arm.taclink.deformation import random_indentations
from tactile_arm.taclink.estimator import TacLinkEstimator
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.learned import FitReport, generate_training_set, LearnedDepthMap
from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer

_CHUNKS = 5


@contextmanager
def one_core() -> Iterator[None]:
    """Pin the process to one CPU and OpenCV to one thread, then restore both."""
    threads = cv2.getNumThreads()
    affinity = os.sched_getaffinity(0) if hasattr(os, 'sched_getaffinity') else None
    cv2.setNumThreads(1)
    if affinity:
        os.sched_setaffinity(0, {min(affinity)})
    try:
        yield
    finally:
        cv2.setNumThreads(threads)
        if affinity:
            os.sched_setaffinity(0, affinity)


def _median_rate(step, n: int, clock: str = 'wall') -> float:
    if clock not in ('wall', 'cpu'):
        raise ValueError("clock must be 'wall' or 'cpu'")
    now = time.perf_counter if clock == 'wall' else time.process_time
    per_chunk = max(1, n // _CHUNKS)
    rates = []
    done = 0
    while done < n:
        count = min(per_chunk, n - done)
        t0 = now()
        for i in range(count):
            step(done + i)
        rates.append(count / max(now() - t0, 1e-9))
        done += count
    return float(np.median(rates))


def _scenes(geometry: BarrelGeometry, count: int, seed: int) -> List[np.ndarray]:
    """Nodal depths of a mix of frames: undeformed, one and two indenters of 5-25 mm."""
    rng = np.random.default_rng(seed)
    scenes = []
    for i in range(count):
        n_contacts = (0, 1, 1, 2)[i % 4]
        inds = random_indentations(rng, geometry, n_contacts, (0.005, 0.025)) \
            if n_contacts else ()
        scenes.append(indenter_depths(geometry, inds))
    return scenes


def bench_render(n_frames: int = 2000, width: int = 320, height: int = 240,
                 seed: int = 0, clock: str = 'wall') -> float:
    """Frames per second of one camera rendering deformed skins.

    ``clock='cpu'`` counts the process's CPU time instead of the wall clock (the figure
    without the time other processes take from the core).
    """
    g = BarrelGeometry()
    renderer = TacLinkRenderer(g, taclink_cameras(g, width=width, height=height),
                               RenderConfig(seed=seed)).renderers[0]
    markers = [g.marker_rest_positions() - d[:, None] * g.radial_directions()
               for d in _scenes(g, 32, seed)]
    with one_core():
        return _median_rate(lambda i: renderer.render(markers[i % len(markers)]), n_frames,
                            clock)


def bench_estimation(n_frames: int = 2000, width: int = 320, height: int = 240,
                     seed: int = 0, estimator: Optional[TacLinkEstimator] = None,
                     clock: str = 'wall') -> float:
    """Frame pairs per second of detect + estimate (faults checked, frozen check included).

    The frames cycle through 64 rendered pairs: a quarter undeformed, half with one and a
    quarter with two indenters of 5-25 mm. ``clock`` as in ``bench_render``.
    """
    g = BarrelGeometry()
    cameras = taclink_cameras(g, width=width, height=height)
    renderer = TacLinkRenderer(g, cameras, RenderConfig(seed=seed))
    frames = [renderer.render_depths(d) for d in _scenes(g, 64, seed)]
    estimator = estimator or TacLinkEstimator(g, cameras)
    with one_core():
        return _median_rate(lambda i: estimator.estimate(frames[i % len(frames)]), n_frames,
                            clock)


def compare_depth_models(model: LearnedDepthMap, n_frames: int = 300, seed: int = 12345
                         ) -> Dict[str, Dict[str, float]]:
    """Compare the geometric inverse with ``model`` on the same held-out frames.

    The frames hold single indenters of 5-25 mm whose deepest node passes 5.5 mm. Per model:
    RMS nodal depth error, RMS contact depth error (Eq. 2), mean and 95th percentile location
    error (mm) of the reported contacts, missed contacts, and frame pairs per second (wall
    clock, all cores: indicative only; ``bench_estimation`` is the throughput figure).
    """
    g = model.geometry
    renderer = TacLinkRenderer(g, model.cameras, RenderConfig(seed=seed))
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < n_frames:
        inds = random_indentations(rng, g, 1, (0.005, 0.025))
        depths = indenter_depths(g, inds)
        if depths.max() < 0.0055:          # keep presses the 5 mm threshold must report
            continue
        cases.append((inds[0], depths, renderer.render_depths(depths)))
    results = {}
    for name, est in (('geometric', TacLinkEstimator(g, model.cameras)),
                      ('learned', TacLinkEstimator(g, model.cameras, depth_model=model))):
        nodal, depth, location = [], [], []
        t0 = time.perf_counter()
        outcomes = [est.estimate(images, check_frozen=False) for _, _, images in cases]
        rate = len(cases) / (time.perf_counter() - t0)
        for (ind, truth, _), out in zip(cases, outcomes):
            nodal.append(out.nodal_depths - truth)
            depth.append(out.contact_depth - truth.max())
            if out.contacts:
                location.append(min(np.linalg.norm(c.rest_location - ind.rest_point(g))
                                    for c in out.contacts))
        loc = np.array(location) * 1e3
        results[name] = {
            'nodal_rmse_mm': float(np.sqrt(np.mean(np.square(nodal))) * 1e3),
            'contact_depth_rmse_mm': float(np.sqrt(np.mean(np.square(depth))) * 1e3),
            'location_mean_mm': float(np.mean(loc)) if loc.size else float('nan'),
            'location_p95_mm': float(np.percentile(loc, 95)) if loc.size else float('nan'),
            'missed_contacts': int(len(cases) - loc.size),
            'frame_pairs_per_s': float(rate)}
    return results


def train_depth_model(n_frames: int = 2000, seed: int = 1, kind: str = 'mlp',
                      epochs: int = 40) -> Tuple[LearnedDepthMap, FitReport]:
    """Fit a learned depth map on ``n_frames`` generated frames (synthetic indenters)."""
    model = LearnedDepthMap(kind=kind, seed=seed)
    features, depths = generate_training_set(n_frames, seed=seed, model=model)
    return model, model.fit(features, depths, epochs=epochs)


def _main() -> None:
    print(f'load average {os.getloadavg()[0]:.2f}')
    for clock in ('wall', 'cpu'):
        print(f'render ({clock} clock): {bench_render(3000, clock=clock):.0f} frames/s per '
              f'camera (320x240, one core)')
        print(f'estimation ({clock} clock): {bench_estimation(3000, clock=clock):.0f} frame '
              f'pairs/s (320x240, one core)')
    model, report = train_depth_model(2000)
    print(f'learned map: {report.samples} spoke samples, train RMSE '
          f'{report.train_rmse_mm:.3f} mm')
    for name, figures in compare_depth_models(model).items():
        print(name, ' '.join(f'{k}={v:.3f}' for k, v in figures.items()))


if __name__ == '__main__':
    _main()
