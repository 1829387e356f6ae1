"""Marker images of the TacLink cameras, rendered from the deformed skin (paper 001, Sec. II).

Each camera sees the white markers on the inner skin as bright blobs on the dark skin. A frame
is built from the marker positions (N, 3) in the link frame, in the ring-major order of
``BarrelGeometry``:

* Field: a camera sees the markers whose rest axial distance from it is at most
  ``field_fraction * length`` (default 0.6: its own half and two rings past the middle, so both
  cameras see the middle rings). Farther markers crowd the image centre below a few pixels of
  spacing; the model treats that part of the view as blocked (the far camera's mount).
* Occlusion ("where the angle allows"): the skin is opaque. Along one azimuth the markers that
  lie farther from the camera are hidden when an indented marker nearer to the camera reaches
  a smaller angle off the optical axis; a marker is drawn only when its off-axis angle is
  below that of every nearer marker on its azimuth by ``occlusion_margin_px`` (the skin's
  bulge between nodes). The inner bone is clear acrylic and hides nothing.
* Blob: the image of a disc of ``marker_diameter`` on the inner wall: its tangential size
  follows the distance and the lens's tangential magnification, its radial size is
  foreshortened by the viewing angle on the wall; the disc is blurred by a Gaussian PSF of
  ``psf_sigma_px`` and drawn as an anisotropic Gaussian of the same second moments.
* Shading: brightness falls off with the distance to the camera's ring light
  (``(falloff_reference / distance) ** falloff_exponent``) and with lens vignetting
  (``1 - vignetting * (theta / theta_max) ** 2``); the dark skin has a faint shaded glow.
* Noise: seeded Gaussian sensor noise from a precomputed bank of noise frames, cut at a random
  offset every frame (never the previous cut, so consecutive frames always differ).
* Reuse (``reuse_tolerance``, 0: off): a camera stream of a slowly changing skin (the
  ``taclink_camera`` node at 100-500 Hz) re-stamps only the markers that moved by more than
  the tolerance since they were last drawn, or whose visibility changed; the others stay where
  they were drawn (at most the tolerance away: 0.05 mm is below 0.05 px anywhere in the
  field). The blob layer is kept as the float sum of the stamps, so an update subtracts the
  old stamps and adds the new ones; a full redraw replaces it when many markers changed and
  every ``reuse_rebuild_frames`` updates. The noise is new in every frame either way.

The output is a uint8 mono8 image of the camera's resolution.
"""

from dataclasses import dataclass, replace
from typing import Optional, Sequence, Tuple

import cv2
import numpy as np

from tactile_arm.taclink.camera import FisheyeCamera, taclink_cameras
from tactile_arm.taclink.geometry import BarrelGeometry

ENCODING = 'mono8'
_STAMP_HALF_SIZES = (3, 4, 5, 7)


@dataclass(frozen=True)
class RenderConfig:
    """Optics, shading and noise of the marker images."""

    marker_diameter: float = 0.004      # m, white markers on the inner skin
    field_fraction: float = 0.6         # of the barrel length, seen by each camera
    occlusion_margin_px: float = 2.0    # a hidden marker is this far behind the crest
    psf_sigma_px: float = 0.5           # lens blur (Gaussian PSF)
    brightness: float = 235.0           # grey level of a large marker near the camera
    falloff_reference: float = 0.045    # m, no falloff closer than this
    falloff_exponent: float = 0.6
    vignetting: float = 0.35            # relative loss at the rim of the field
    background: float = 14.0            # grey level of the dark inner skin at the centre
    background_glow: float = 10.0       # extra skin glow towards the rim
    noise_sigma: float = 2.5            # grey levels, Gaussian sensor noise
    noise_bank: int = 6                 # precomputed noise frames
    noise_pad: int = 24                 # px of random offset of the noise cut
    seed: int = 0
    max_blob_sigma_px: float = 3.0      # bounds the blob size and the stamp support
    reuse_tolerance: float = 0.0        # m, re-stamp markers that moved more (0: every frame)
    reuse_rebuild_frames: int = 256     # incremental updates between two full redraws
    reuse_max_fraction: float = 0.5     # more changed markers than this share: full redraw

    def __post_init__(self) -> None:
        if not 0.0 < self.field_fraction <= 1.0:
            raise ValueError('field_fraction must be in (0, 1]')
        if self.marker_diameter <= 0.0 or self.psf_sigma_px <= 0.0:
            raise ValueError('marker_diameter and psf_sigma_px must be positive')
        if not 0.0 <= self.vignetting < 1.0:
            raise ValueError('vignetting must be in [0, 1)')
        if self.noise_sigma < 0.0 or self.noise_bank < 1 or self.noise_pad < 1:
            raise ValueError('noise_sigma >= 0, noise_bank >= 1 and noise_pad >= 1 needed')
        if not 0.0 < self.brightness <= 255.0:
            raise ValueError('brightness must be in (0, 255]')
        if self.reuse_tolerance < 0.0 or self.reuse_rebuild_frames < 1 \
                or not 0.0 <= self.reuse_max_fraction <= 1.0:
            raise ValueError('need reuse_tolerance >= 0, reuse_rebuild_frames >= 1 and '
                             'reuse_max_fraction in [0, 1]')


class MarkerRenderer:
    """Renders one camera's mono8 marker image from the marker positions."""

    def __init__(self, camera: FisheyeCamera, geometry: Optional[BarrelGeometry] = None,
                 config: Optional[RenderConfig] = None) -> None:
        self.camera = camera
        self.geometry = geometry or BarrelGeometry()
        self.config = config or RenderConfig()
        g, c, k = self.geometry, self.config, camera.intrinsics
        self.width, self.height = k.width, k.height
        rest = g.marker_rest_positions()
        rest_distance = (rest - camera.position) @ camera.axis
        ring_distance = rest_distance.reshape(g.n_rings, g.n_per_ring)[:, 0]
        # Rings in the camera's field, nearest first (the occlusion sweep order).
        order = np.argsort(ring_distance)
        self.ring_order = order[ring_distance[order] <= c.field_fraction * g.length + 1e-9]
        self.in_field = np.zeros(g.n_rings, dtype=bool)
        self.in_field[self.ring_order] = True
        self._margin_rad = c.occlusion_margin_px / max(k.fx, k.fy)
        theta_rest = camera.off_axis_angle(rest)
        self._theta_max = float(theta_rest.reshape(g.n_rings, -1)[self.ring_order].max())
        # Stamp supports: a few half-sizes, each blob drawn with the smallest that holds 3 sigma.
        self._pad = int(np.ceil(3.0 * c.max_blob_sigma_px)) + 1
        self._stride = self.width + 2 * self._pad
        self._stamps = []
        for half in _STAMP_HALF_SIZES + (self._pad - 1,):
            if half > self._pad - 1 or any(half == s[0] for s in self._stamps):
                continue
            side = np.arange(-half, half + 1, dtype=np.float32)
            dy, dx = [a.ravel() for a in np.meshgrid(side, side, indexing='ij')]
            offsets = (dy.astype(np.int64) * self._stride + dx.astype(np.int64))
            self._stamps.append((half, dx, dy, offsets))
        self._acc_size = (self.height + 2 * self._pad) * self._stride
        self._rng = np.random.default_rng(c.seed)
        self._noise = self._make_noise_bank()
        self._last_cut = -1
        self.reset_reuse()

    def reset_reuse(self) -> None:
        """Forget the drawn markers: the next frame is drawn in full."""
        self._acc: Optional[np.ndarray] = None       # float sum of the drawn stamps
        self._drawn = np.zeros((0, 3))               # marker positions as drawn
        self._drawn_visible = np.zeros(0, dtype=bool)
        self._layer: Optional[np.ndarray] = None     # uint8 blob layer of _acc
        self._updates = 0
        self.last_restamped = 0                      # markers stamped for the last frame

    # --- visibility ---------------------------------------------------------------------
    def visible(self, markers: np.ndarray) -> np.ndarray:
        """Mask (N,) of the markers this camera sees (field and skin occlusion)."""
        g = self.geometry
        theta = self.camera.off_axis_angle(markers).reshape(g.n_rings, g.n_per_ring)
        swept = theta[self.ring_order]
        nearer = np.minimum.accumulate(
            np.vstack([np.full((1, g.n_per_ring), np.inf), swept[:-1]]), axis=0)
        mask = np.zeros_like(theta, dtype=bool)
        mask[self.ring_order] = swept < nearer - self._margin_rad
        return mask.ravel()

    # --- rendering ----------------------------------------------------------------------
    def render(self, markers: np.ndarray) -> np.ndarray:
        """Mono8 image (height, width) of the markers (N, 3) in the link frame."""
        markers = np.asarray(markers, dtype=float)
        if markers.shape != (self.geometry.n_nodes, 3):
            raise ValueError(f'need marker positions ({self.geometry.n_nodes}, 3), '
                             f'got {markers.shape}')
        if self.config.reuse_tolerance > 0.0:
            blobs = self._reused_layer(markers)
        else:
            visible = self.visible(markers)
            blobs = self._blob_layer(markers[visible])
            self.last_restamped = int(visible.sum())
        return cv2.add(self._noise_cut(), blobs)

    def _blob_layer(self, markers: np.ndarray) -> np.ndarray:
        return self._to_layer(self._accumulate(*self._stamp_weights(markers)))

    def _accumulate(self, index: np.ndarray, weight: np.ndarray) -> np.ndarray:
        if index.size:
            return np.bincount(index, weights=weight, minlength=self._acc_size)
        return np.zeros(self._acc_size)

    def _to_layer(self, acc: np.ndarray) -> np.ndarray:
        acc = acc.reshape(self.height + 2 * self._pad, self._stride)
        return cv2.convertScaleAbs(acc[self._pad:self._pad + self.height,
                                       self._pad:self._pad + self.width])

    def _reused_layer(self, markers: np.ndarray) -> np.ndarray:
        """Blob layer that re-stamps only the markers that changed (``reuse_tolerance``)."""
        c = self.config
        if self._acc is not None:
            moved = np.abs(markers - self._drawn).max(axis=1) > c.reuse_tolerance
            if not moved.any():
                self.last_restamped = 0
                return self._layer
        visible = self.visible(markers)
        if self._acc is None or self._updates >= c.reuse_rebuild_frames:
            return self._redraw(markers, visible)
        add = visible & (moved | ~self._drawn_visible)
        remove = self._drawn_visible & (moved | ~visible)
        changed = int(add.sum() + remove.sum())
        if changed == 0:
            self.last_restamped = 0
            return self._layer
        if changed > c.reuse_max_fraction * max(int(self._drawn_visible.sum()), 1):
            return self._redraw(markers, visible)
        # one pass over the new stamps (+) and the old ones they replace (-)
        sign = np.concatenate([np.ones(int(add.sum()), np.float32),
                               -np.ones(int(remove.sum()), np.float32)])
        index, weight = self._stamp_weights(
            np.concatenate([markers[add], self._drawn[remove]]), sign)
        if index.size:
            # summed per pixel over the span they touch: np.add.at takes its slow unbuffered
            # path for float32 weights into the float64 sum (8-30x slower here)
            lo, hi = int(index.min()), int(index.max()) + 1
            self._acc[lo:hi] += np.bincount(index - lo, weights=weight, minlength=hi - lo)
        self._drawn[add] = markers[add]
        self._drawn_visible = visible.copy()
        self._updates += 1
        self.last_restamped = int(add.sum())
        self._layer = self._to_layer(self._acc)
        return self._layer

    def _redraw(self, markers: np.ndarray, visible: np.ndarray) -> np.ndarray:
        self._acc = self._accumulate(*self._stamp_weights(markers[visible]))
        self._drawn = markers.copy()
        self._drawn_visible = visible.copy()
        self._updates = 0
        self.last_restamped = int(visible.sum())
        self._layer = self._to_layer(self._acc)
        return self._layer

    def _stamp_weights(self, markers: np.ndarray, sign: Optional[np.ndarray] = None
                       ) -> Tuple[np.ndarray, np.ndarray]:
        """Accumulator indices and grey-level weights of the blobs of ``markers`` (N, 3).

        ``sign`` (N,) scales each marker's weights (-1: remove a drawn blob).
        """
        c, k = self.config, self.camera.intrinsics
        pc = self.camera.link_to_camera(markers)
        pixels, inside = self.camera.project_camera_frame(pc)
        pc, pixels = pc[inside], pixels[inside]
        rho = np.hypot(pc[:, 0], pc[:, 1])
        dist = np.sqrt(rho * rho + pc[:, 2] * pc[:, 2])
        theta = np.arctan2(rho, pc[:, 2])
        # Marker disc radius in px: tangential magnification f theta_d / sin(theta), radial
        # magnification f d(theta_d)/d(theta) times the foreshortening sin(theta) on the wall.
        ang = 0.5 * c.marker_diameter / dist
        f = 0.5 * (k.fx + k.fy)
        theta_d = k.distort(theta)
        eps = 1e-6
        mag_t = f * np.where(theta > eps, theta_d / np.maximum(np.sin(theta), eps), 1.0)
        dtd = (k.distort(theta + eps) - k.distort(theta - eps)) / (2.0 * eps)
        mag_r = f * dtd * np.sin(theta)
        r_t = ang * mag_t
        r_r = ang * mag_r
        psf2 = c.psf_sigma_px ** 2
        s_t = np.minimum(np.sqrt(0.25 * r_t * r_t + psf2), c.max_blob_sigma_px)
        s_r = np.minimum(np.sqrt(0.25 * r_r * r_r + psf2), c.max_blob_sigma_px)
        falloff = (c.falloff_reference / np.maximum(dist, c.falloff_reference)) \
            ** c.falloff_exponent
        vignette = 1.0 - c.vignetting * np.minimum(theta / self._theta_max, 1.0) ** 2
        peak = c.brightness * falloff * vignette * np.minimum(1.0, r_t * r_r / (2.0 * s_t * s_r))
        # Radial unit vector of each blob in the image (its orientation).
        du = pixels[:, 0] - k.cx
        dv = pixels[:, 1] - k.cy
        norm = np.hypot(du, dv)
        er_x = np.divide(du, norm, out=np.ones_like(du), where=norm > 1e-9)
        er_y = np.divide(dv, norm, out=np.zeros_like(dv), where=norm > 1e-9)
        iu = np.rint(pixels[:, 0]).astype(np.int64)
        iv = np.rint(pixels[:, 1]).astype(np.int64)
        fu = (pixels[:, 0] - iu).astype(np.float32)
        fv = (pixels[:, 1] - iv).astype(np.float32)
        base = (iv + self._pad) * self._stride + (iu + self._pad)
        inv_r = (0.5 / (s_r * s_r)).astype(np.float32)
        inv_t = (0.5 / (s_t * s_t)).astype(np.float32)
        er_x = er_x.astype(np.float32)
        er_y = er_y.astype(np.float32)
        peak = peak.astype(np.float32)
        if sign is not None:
            peak = peak * sign[inside]
        need = 3.0 * np.maximum(s_r, s_t)
        index_parts, weight_parts = [], []
        lower = -1.0
        for half, dx, dy, offsets in self._stamps:
            sel = np.flatnonzero((need > lower) & (need <= half)) if half < self._pad - 1 \
                else np.flatnonzero(need > lower)
            lower = float(half)
            if sel.size == 0:
                continue
            x = dx[None, :] - fu[sel, None]
            y = dy[None, :] - fv[sel, None]
            a = x * er_x[sel, None] + y * er_y[sel, None]
            b = y * er_x[sel, None] - x * er_y[sel, None]
            q = a * a * inv_r[sel, None] + b * b * inv_t[sel, None]
            weight_parts.append((np.exp(-q) * peak[sel, None]).ravel())
            index_parts.append((base[sel, None] + offsets[None, :]).ravel())
        if not index_parts:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.float32)
        return np.concatenate(index_parts), np.concatenate(weight_parts)

    def _make_noise_bank(self) -> np.ndarray:
        c, k = self.config, self.camera.intrinsics
        p = c.noise_pad
        h, w = self.height + p, self.width + p
        # Background: the dark skin, glowing faintly towards the rim (shifted by half the pad
        # so a cut at any offset stays close to centred).
        vv, uu = np.mgrid[0:h, 0:w].astype(float)
        r2 = ((uu - p / 2 - k.cx) ** 2 + (vv - p / 2 - k.cy) ** 2) / (
            0.25 * min(self.width, self.height) ** 2)
        shade = c.background + c.background_glow * np.minimum(r2, 1.0)
        noise = self._rng.normal(0.0, c.noise_sigma, size=(c.noise_bank, h, w))
        return np.clip(np.rint(shade[None] + noise), 0, 255).astype(np.uint8)

    def _noise_cut(self) -> np.ndarray:
        c = self.config
        n_cuts = c.noise_bank * c.noise_pad * c.noise_pad
        cut = int(self._rng.integers(n_cuts - 1)) if n_cuts > 1 else 0
        if self._last_cut >= 0 and n_cuts > 1:
            cut = (self._last_cut + 1 + cut) % n_cuts
        self._last_cut = cut
        bank, rest = divmod(cut, c.noise_pad * c.noise_pad)
        oy, ox = divmod(rest, c.noise_pad)
        return self._noise[bank, oy:oy + self.height, ox:ox + self.width]


class TacLinkRenderer:
    """Both TacLink cameras: one image per camera from the same marker positions."""

    def __init__(self, geometry: Optional[BarrelGeometry] = None,
                 cameras: Optional[Sequence[FisheyeCamera]] = None,
                 config: Optional[RenderConfig] = None) -> None:
        self.geometry = geometry or BarrelGeometry()
        self.cameras = tuple(cameras) if cameras is not None else taclink_cameras(self.geometry)
        config = config or RenderConfig()
        self.renderers = tuple(
            MarkerRenderer(cam, self.geometry, replace(config, seed=config.seed + 7919 * i))
            for i, cam in enumerate(self.cameras))
        # marker = x_i^o(marker) + d_i (Eq. 1): the node -> marker offset, computed once
        self._node_to_marker = self.geometry.marker_rest_positions() \
            - self.geometry.node_rest_positions()

    def render(self, markers: np.ndarray) -> Tuple[np.ndarray, ...]:
        """One mono8 image per camera."""
        return tuple(r.render(markers) for r in self.renderers)

    def render_nodes(self, nodes: np.ndarray) -> Tuple[np.ndarray, ...]:
        """Images of the skin whose outer nodes sit at ``nodes`` (N, 3), e.g. from MuJoCo.

        Each marker moves with its node (``deformation.markers_from_nodes``).
        """
        nodes = np.asarray(nodes, dtype=float)
        if nodes.shape != self._node_to_marker.shape:
            raise ValueError(f'need node positions {self._node_to_marker.shape}, '
                             f'got {nodes.shape}')
        return self.render(nodes + self._node_to_marker)

    def render_depths(self, depths: np.ndarray) -> Tuple[np.ndarray, ...]:
        """Images of the skin with nodal inward depths (N,) (Eq. 1 along -u_i)."""
        g = self.geometry
        markers = g.marker_rest_positions() - np.asarray(depths)[:, None] \
            * g.radial_directions()
        return self.render(markers)
