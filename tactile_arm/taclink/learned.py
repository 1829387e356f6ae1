"""Data-driven map from marker displacements to nodal depths (the paper's sim2real idea).

The paper learns image -> nodal displacement with a DNN trained on simulated skin data. Here
the map is a small numpy model, fitted on generated data (``generate_training_set``: the
synthetic indenters of ``deformation.py`` through the renderer and the detector, or, later,
frames and ground truth recorded from the MuJoCo skin) and stored as ``.npz``.

Features, per azimuth spoke (the skin is the same all round, so one model serves every spoke
and each frame gives 24 samples): for each camera the pixel displacement of the b-th detected
marker on the spoke (ordered by angle) from the b-th rest marker, and a flag for each missing
marker. Targets: the inward depths of the spoke's 16 nodes (Eq. 1: d_i = -depth_i u_i).

Models: ``'mlp'`` (one hidden ReLU layer, Adam, mean squared error in mm) or ``'ridge'``
(closed-form ridge regression, the linear baseline).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from tactile_arm.taclink.camera import FisheyeCamera, taclink_cameras
from tactile_arm.taclink.deformation import generate_dataset
from tactile_arm.taclink.detector import Blobs, detect_markers, DetectorConfig
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.inverse import GeometricInverse, InverseConfig
from tactile_arm.taclink.renderer import RenderConfig, TacLinkRenderer

_FORMAT = 'tactile_arm.taclink.learned/1'


@dataclass(frozen=True)
class FitReport:
    """Outcome of a fit."""

    samples: int
    train_rmse_mm: float
    loss_history: Tuple[float, ...]


class LearnedDepthMap:
    """Per-spoke map: both cameras' marker displacements -> the spoke's nodal depths."""

    def __init__(self, geometry: Optional[BarrelGeometry] = None,
                 cameras: Optional[Sequence[FisheyeCamera]] = None,
                 inverse_config: Optional[InverseConfig] = None, kind: str = 'mlp',
                 hidden: int = 128, ridge: float = 1e-2, seed: int = 0) -> None:
        if kind not in ('mlp', 'ridge'):
            raise ValueError("kind must be 'mlp' or 'ridge'")
        if hidden < 1:
            raise ValueError('hidden must be >= 1')
        self.geometry = geometry or BarrelGeometry()
        self.cameras = tuple(cameras) if cameras is not None else taclink_cameras(self.geometry)
        self.kind = kind
        self.hidden = int(hidden)
        self.ridge = float(ridge)
        self.seed = int(seed)
        self._spokes = GeometricInverse(self.geometry, self.cameras, inverse_config)
        n = self._spokes.n
        f = np.repeat([0.5 * (c.intrinsics.fx + c.intrinsics.fy) for c in self.cameras],
                      self.geometry.n_per_ring)[:, None]
        self._px_per_rad = f                                   # (2K, 1)
        self._rest = self._spokes.rest_angles                   # (2K, n), nearest ring first
        self.n_features = 4 * n
        self.n_outputs = self.geometry.n_rings
        self.params: Dict[str, np.ndarray] = {}
        self._max_depth = self.geometry.max_depth().reshape(self.geometry.n_rings, -1).T

    # --- features -------------------------------------------------------------------------
    def features(self, blobs: Sequence[Blobs]) -> np.ndarray:
        """Return the per-spoke feature rows (K, 4 n) of one frame pair's blobs."""
        table, _ = self._spokes.spoke_table(blobs)
        missing = np.isnan(table)
        shift = np.where(missing, 0.0, (table - self._rest) * self._px_per_rad)
        k = self.geometry.n_per_ring
        return np.concatenate([shift[:k], missing[:k], shift[k:], missing[k:]],
                              axis=1).astype(np.float32)

    def features_from_images(self, images: Sequence[np.ndarray],
                             detector_config: Optional[DetectorConfig] = None) -> np.ndarray:
        """Per-spoke features (K, 4 n) of one frame pair (mono8 images)."""
        return self.features([detect_markers(im, detector_config) for im in images])

    # --- fitting --------------------------------------------------------------------------
    def _targets(self, targets: np.ndarray) -> np.ndarray:
        """Depths (frames, N) from depths (frames, N) or displacements (frames, N, 3)."""
        t = np.asarray(targets, dtype=float)
        if t.ndim == 3:
            t = -np.einsum('fni,ni->fn', t, self.geometry.radial_directions())  # Eq. 1
        if t.ndim != 2 or t.shape[1] != self.geometry.n_nodes:
            raise ValueError(f'targets must be (frames, {self.geometry.n_nodes}) depths or '
                             f'(frames, {self.geometry.n_nodes}, 3) displacements')
        return t

    def _per_spoke(self, features: np.ndarray, depths: Optional[np.ndarray] = None
                   ) -> Tuple[np.ndarray, Optional[np.ndarray]]:
        x = np.asarray(features, dtype=np.float32)
        if x.ndim == 2:
            x = x[None]
        if x.shape[1:] != (self.geometry.n_per_ring, self.n_features):
            raise ValueError(f'features must be (frames, {self.geometry.n_per_ring}, '
                             f'{self.n_features})')
        x = x.reshape(-1, self.n_features)
        if depths is None:
            return x, None
        y = depths.reshape(depths.shape[0], self.geometry.n_rings, self.geometry.n_per_ring)
        y = np.transpose(y, (0, 2, 1)).reshape(-1, self.n_outputs)
        return x, (y * 1e3).astype(np.float32)          # mm

    def fit(self, features: np.ndarray, targets: np.ndarray, epochs: int = 40,
            batch: int = 512, learning_rate: float = 2e-3, weight_decay: float = 1e-5,
            ) -> FitReport:
        """Fit the map.

        ``features``: (frames, K, 4 n); ``targets``: nodal depths (frames, N) or nodal
        displacements d_i (frames, N, 3).
        """
        depths = self._targets(targets)
        x, y = self._per_spoke(features, depths)
        if x.shape[0] != y.shape[0]:
            raise ValueError('features and targets hold different numbers of frames')
        self.params = {'x_mean': x.mean(axis=0), 'x_std': x.std(axis=0) + 1e-3}
        xn = (x - self.params['x_mean']) / self.params['x_std']
        history: List[float] = []
        if self.kind == 'ridge':
            a = np.hstack([xn, np.ones((xn.shape[0], 1), np.float32)]).astype(np.float64)
            reg = self.ridge * xn.shape[0] * np.eye(a.shape[1])
            reg[-1, -1] = 0.0
            w = np.linalg.solve(a.T @ a + reg, a.T @ y)
            self.params.update(w_out=w[:-1].astype(np.float32), b_out=w[-1].astype(np.float32))
        else:
            history = self._fit_mlp(xn, y, epochs, batch, learning_rate, weight_decay)
        rmse = float(np.sqrt(np.mean((self._forward(xn) - y) ** 2)))
        return FitReport(samples=int(x.shape[0]), train_rmse_mm=rmse,
                         loss_history=tuple(history))

    def _fit_mlp(self, x: np.ndarray, y: np.ndarray, epochs: int, batch: int,
                 learning_rate: float, weight_decay: float) -> List[float]:
        rng = np.random.default_rng(self.seed)
        n_in, n_h, n_out = x.shape[1], self.hidden, y.shape[1]
        p = {'w_h': (rng.standard_normal((n_in, n_h)) * np.sqrt(2.0 / n_in)).astype(np.float32),
             'b_h': np.zeros(n_h, np.float32),
             'w_out': (rng.standard_normal((n_h, n_out)) * np.sqrt(1.0 / n_h)).astype(
                 np.float32),
             'b_out': y.mean(axis=0).astype(np.float32)}
        m = {k: np.zeros_like(v) for k, v in p.items()}
        v = {k: np.zeros_like(val) for k, val in p.items()}
        b1, b2, eps = 0.9, 0.999, 1e-8
        step = 0
        history = []
        for epoch in range(epochs):
            order = rng.permutation(x.shape[0])
            lr = learning_rate * (0.5 * (1.0 + np.cos(np.pi * epoch / epochs)))
            total = 0.0
            for start in range(0, x.shape[0], batch):
                idx = order[start:start + batch]
                xb, yb = x[idx], y[idx]
                z = xb @ p['w_h'] + p['b_h']
                h = np.maximum(z, 0.0)
                out = h @ p['w_out'] + p['b_out']
                err = out - yb
                total += float((err * err).sum())
                g_out = (2.0 / err.size) * err
                grads = {'w_out': h.T @ g_out, 'b_out': g_out.sum(axis=0)}
                g_h = (g_out @ p['w_out'].T) * (z > 0.0)
                grads['w_h'] = xb.T @ g_h
                grads['b_h'] = g_h.sum(axis=0)
                step += 1
                for k in p:
                    g = grads[k] + weight_decay * p[k]
                    m[k] = b1 * m[k] + (1.0 - b1) * g
                    v[k] = b2 * v[k] + (1.0 - b2) * g * g
                    m_hat = m[k] / (1.0 - b1 ** step)
                    v_hat = v[k] / (1.0 - b2 ** step)
                    p[k] -= (lr * m_hat / (np.sqrt(v_hat) + eps)).astype(np.float32)
            history.append(total / y.size)
        self.params.update(p)
        return history

    def _forward(self, xn: np.ndarray) -> np.ndarray:
        p = self.params
        if 'w_h' in p:
            return np.maximum(xn @ p['w_h'] + p['b_h'], 0.0) @ p['w_out'] + p['b_out']
        return xn @ p['w_out'] + p['b_out']

    # --- inference ------------------------------------------------------------------------
    @property
    def fitted(self) -> bool:
        return 'w_out' in self.params

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Nodal depths (frames, N) (or (N,) for one frame's (K, 4 n) features), in m."""
        if not self.fitted:
            raise RuntimeError('the model is not fitted')
        single = np.asarray(features).ndim == 2
        x, _ = self._per_spoke(features)
        out = self._forward((x - self.params['x_mean']) / self.params['x_std']) * 1e-3
        k, r = self.geometry.n_per_ring, self.geometry.n_rings
        out = out.reshape(-1, k, r)
        out = np.clip(out, 0.0, self._max_depth[None])
        depths = np.transpose(out, (0, 2, 1)).reshape(-1, r * k)
        return depths[0] if single else depths

    def nodal_depths(self, blobs: Sequence[Blobs]) -> Tuple[np.ndarray, np.ndarray]:
        """Return depths (N,) of every node, all counted as observed (DepthModel)."""
        depths = self.predict(self.features(blobs))
        return depths, np.ones(depths.shape, dtype=bool)

    # --- files ----------------------------------------------------------------------------
    def save(self, path: Union[str, Path]) -> None:
        """Store the fitted model as .npz (parameters and the shape it was fitted for)."""
        if not self.fitted:
            raise RuntimeError('the model is not fitted')
        g = self.geometry
        meta = np.array([_FORMAT, self.kind], dtype=object)
        np.savez(path, meta=meta.astype(str), hidden=self.hidden, ridge=self.ridge,
                 seed=self.seed, n_rings=g.n_rings, n_per_ring=g.n_per_ring,
                 n_features=self.n_features, **{'p_' + k: v for k, v in self.params.items()})

    @classmethod
    def load(cls, path: Union[str, Path], geometry: Optional[BarrelGeometry] = None,
             cameras: Optional[Sequence[FisheyeCamera]] = None,
             inverse_config: Optional[InverseConfig] = None) -> 'LearnedDepthMap':
        """Load a model saved by ``save``; refuses one fitted for another skin layout."""
        with np.load(path, allow_pickle=False) as data:
            meta = [str(x) for x in data['meta']]
            if meta[0] != _FORMAT:
                raise ValueError(f'{path} is not a {_FORMAT} model')
            model = cls(geometry, cameras, inverse_config, kind=meta[1],
                        hidden=int(data['hidden']), ridge=float(data['ridge']),
                        seed=int(data['seed']))
            g = model.geometry
            if (int(data['n_rings']), int(data['n_per_ring']), int(data['n_features'])) != \
                    (g.n_rings, g.n_per_ring, model.n_features):
                raise ValueError('the model was fitted for another skin layout or field')
            model.params = {k[2:]: data[k] for k in data.files if k.startswith('p_')}
        return model


def generate_training_set(n_frames: int, seed: int = 0,
                          geometry: Optional[BarrelGeometry] = None,
                          render_config: Optional[RenderConfig] = None,
                          detector_config: Optional[DetectorConfig] = None,
                          model: Optional[LearnedDepthMap] = None, max_contacts: int = 2,
                          depth_range: Tuple[float, float] = (0.0, 0.025)
                          ) -> Tuple[np.ndarray, np.ndarray]:
    """Generate features (frames, K, 4 n) and true nodal depths (frames, N).

    Synthetic indenters are rendered and detected like live frames.
    """
    geometry = geometry or BarrelGeometry()
    model = model or LearnedDepthMap(geometry)
    render_config = render_config or RenderConfig(seed=seed)
    renderer = TacLinkRenderer(geometry, model.cameras, render_config)
    depths, _ = generate_dataset(geometry, n_frames, seed=seed, max_contacts=max_contacts,
                                 depth_range=depth_range)
    features = np.stack([model.features_from_images(renderer.render_depths(d), detector_config)
                         for d in depths])
    return features, depths


def evaluate(predicted: Iterable[np.ndarray], truth: np.ndarray) -> Dict[str, float]:
    """RMS errors (mm) of nodal depths and of the contact depth d_c (Eq. 2)."""
    pred = np.asarray(list(predicted), dtype=float)
    truth = np.asarray(truth, dtype=float)
    return {'nodal_rmse_mm': float(np.sqrt(np.mean((pred - truth) ** 2)) * 1e3),
            'contact_depth_rmse_mm': float(np.sqrt(np.mean(
                (pred.max(axis=1) - truth.max(axis=1)) ** 2)) * 1e3)}
