"""Marker detection in TacLink camera images (paper 001, Sec. II-B: binary tactile images).

The image is binarised with a fixed threshold (and, to split touching blobs, against a share of
the local maximum), the bright blobs are labelled as connected components (8-connectivity) and
each blob's sub-pixel centroid is the first moment of its background-subtracted grey levels
over the component's pixels. Blobs outside an area window
(noise specks, merged clumps) are dropped.

``match_to_reference`` is the plain nearest-neighbour matcher with gating of detected blobs to
reference markers (missing markers and extra blobs left unmatched); the estimator adds the
skin's occlusion structure on top of it.
"""

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import cv2
import numpy as np


@dataclass(frozen=True)
class DetectorConfig:
    """Binarisation and blob filtering."""

    threshold: int = 45             # grey level of the binarisation
    local_peak_fraction: float = 0.5  # also below this share of the local max is background
    local_window: int = 5           # px, window of the local max (odd)
    background: float = 20.0        # grey level subtracted before the intensity moments
    min_area: int = 1               # px, smaller components are noise
    max_area: int = 400             # px, larger components are not one marker
    connectivity: int = 8

    def __post_init__(self) -> None:
        if not 0 < self.threshold < 255:
            raise ValueError('threshold must be in (0, 255)')
        if not 0.0 <= self.background < self.threshold:
            raise ValueError('background must be in [0, threshold)')
        if not 1 <= self.min_area <= self.max_area:
            raise ValueError('need 1 <= min_area <= max_area')
        if self.connectivity not in (4, 8):
            raise ValueError('connectivity must be 4 or 8')
        if not 0.0 <= self.local_peak_fraction < 1.0:
            raise ValueError('local_peak_fraction must be in [0, 1)')
        if self.local_window < 3 or self.local_window % 2 == 0:
            raise ValueError('local_window must be odd and >= 3')


@dataclass(frozen=True)
class Blobs:
    """Detected marker blobs of one image."""

    centroids: np.ndarray   # (M, 2) sub-pixel (u, v)
    areas: np.ndarray       # (M,) px above the threshold
    bright_pixels: int      # pixels above the threshold in the whole image

    def __len__(self) -> int:
        return int(self.centroids.shape[0])


def binarise(image: np.ndarray, config: DetectorConfig) -> np.ndarray:
    """Binarise: 255 where brighter than the threshold and than a share of the local max.

    The share of the brightest pixel around (``local_peak_fraction``) splits touching blobs.
    """
    return MarkerDetector(config).binarise(image)


_WINDOWS: dict = {}


def _window(size: int) -> np.ndarray:
    if size not in _WINDOWS:
        _WINDOWS[size] = cv2.getStructuringElement(cv2.MORPH_RECT, (size, size))
    return _WINDOWS[size]


class MarkerDetector:
    """Binarise, label and take the sub-pixel intensity centroids of marker images.

    Keeps what does not change from frame to frame (the buffers of a layout of regions of
    interest), so a stream of frame pairs allocates nothing per frame. Each image is
    binarised where it lies (no copy of its grey levels); the binary ROIs are stacked on one
    canvas, separated by dark rows wider than the local window, so the labelling and the
    moments run once for all of them. Not shared between threads.
    """

    def __init__(self, config: Optional[DetectorConfig] = None) -> None:
        self.config = config or DetectorConfig()
        self._kernel = _window(self.config.local_window)
        self._layout: Optional[tuple] = None

    def binarise(self, image: np.ndarray, out: Optional[np.ndarray] = None) -> np.ndarray:
        """255 where a pixel is brighter than the threshold and than the local share.

        ``out`` (the image's shape, uint8, not the image itself) receives the result: the
        local levels are computed in it first, then compared in place.
        """
        c = self.config
        if c.local_peak_fraction <= 0.0:
            return cv2.threshold(image, c.threshold, 255, cv2.THRESH_BINARY, dst=out)[1]
        level = cv2.dilate(image, self._kernel, dst=out)
        level = cv2.convertScaleAbs(level, dst=level, alpha=c.local_peak_fraction)
        level = cv2.max(level, float(c.threshold), dst=level)
        return cv2.compare(image, level, cv2.CMP_GT, dst=level)

    def _buffers(self, shapes: Tuple[Tuple[int, int], ...]) -> tuple:
        """The zeroed binary canvas for views of these shapes, each view's top row and the
        canvas's label image. Outside the views the canvas stays zero (each view is only
        ever written at its own place)."""
        if self._layout is None or self._layout[0] != shapes:
            gap = self.config.local_window // 2 + 2
            width = max(w for _, w in shapes)
            starts = [0]
            for h, _ in shapes:
                starts.append(starts[-1] + h + gap)
            canvas = np.zeros((starts[-1] - gap, width), np.uint8)
            labels = np.empty(canvas.shape, np.uint16)
            self._layout = (shapes, canvas, starts, labels)
        return self._layout[1:]

    def detect_many(self, images: Sequence[np.ndarray],
                    rois: Optional[Sequence[Optional[Tuple[int, int, int, int]]]] = None
                    ) -> Tuple[Blobs, ...]:
        """Blobs of several mono8 images in one pass; centroids in full-image pixels."""
        c = self.config
        rois = list(rois) if rois is not None else [None] * len(images)
        views = []
        for image, roi in zip(images, rois):
            x0, y0, x1, y1 = roi if roi is not None else (0, 0, image.shape[1], image.shape[0])
            views.append((image[y0:y1, x0:x1], x0, y0))
        canvas, starts, label_image = self._buffers(tuple(v.shape for v, _, _ in views))
        bright = []
        for (v, _, _), top in zip(views, starts):
            slot = canvas[top:top + v.shape[0], :v.shape[1]]
            self.binarise(v, out=slot)
            bright.append(cv2.countNonZero(slot))
        points = cv2.findNonZero(canvas) if sum(bright) else None
        if points is None:
            return tuple(Blobs(np.zeros((0, 2)), np.zeros(0, dtype=np.int64), 0)
                         for _ in views)
        count, labels = cv2.connectedComponents(canvas, label_image,
                                                connectivity=c.connectivity, ltype=cv2.CV_16U)
        points = points.reshape(-1, 2)
        x = points[:, 0]
        y = points[:, 1]
        lab = labels.ravel().take(y * canvas.shape[1] + x)
        # Grey levels of the bright pixels, from each image where it lies (points come in
        # raster order: view by view), minus the background: the moments' weights.
        ends = np.searchsorted(y, starts[1:-1]).tolist() + [y.size]
        grey = []
        first = 0
        for (image, (v, x0, y0)), top, last in zip(zip(images, views), starts, ends):
            flat = (y[first:last] + (y0 - top)) * image.shape[1] + (x[first:last] + x0)
            grey.append(np.ravel(image).take(flat))
            first = last
        weight = (grey[0] if len(grey) == 1 else np.concatenate(grey)) - c.background
        area = np.bincount(lab, minlength=count)
        sw = np.bincount(lab, weights=weight, minlength=count)
        sx = np.bincount(lab, weights=weight * x, minlength=count)
        sy = np.bincount(lab, weights=weight * y, minlength=count)
        keep = (area >= c.min_area) & (area <= c.max_area)
        keep[0] = False
        sw = sw[keep]
        cx = sx[keep] / sw
        cy = sy[keep] / sw
        areas = area[keep]
        # Components are labelled in raster order and the views are stacked, so each
        # view's components follow the previous view's: split the list where the labels
        # of the later views begin (checked; else by the centroids' rows).
        firsts = [int(lab[e:].min()) if e < lab.size else count for e in ends[:-1]]
        if all(e == 0 or int(lab[:e].max()) < f for e, f in zip(ends[:-1], firsts)):
            bounds = [0] + [int(np.count_nonzero(keep[:f])) for f in firsts] + [cx.size]
        else:
            which = np.searchsorted(np.array(starts[1:-1]), cy, side='right')
            bounds = [0] + np.searchsorted(np.sort(which), np.arange(1, len(views))).tolist() \
                + [cx.size]
            order = np.argsort(which, kind='stable')
            cx, cy, areas = cx[order], cy[order], areas[order]
        result = []
        for i, (_, x0, y0) in enumerate(views):
            a, b = bounds[i], bounds[i + 1]
            centroids = np.empty((b - a, 2))
            centroids[:, 0] = cx[a:b] + x0
            centroids[:, 1] = cy[a:b] - starts[i] + y0
            result.append(Blobs(centroids, areas[a:b], int(bright[i])))
        return tuple(result)


def detect_markers(image: np.ndarray, config: Optional[DetectorConfig] = None,
                   roi: Optional[Tuple[int, int, int, int]] = None) -> Blobs:
    """Blobs of a mono8 image: binarise, label, sub-pixel intensity centroids.

    ``roi`` (x0, y0, x1, y1) limits the search to the part of the image that can hold
    markers (the lens's image circle); centroids stay in full-image pixels.
    """
    return detect_markers_many([image], config, [roi])[0]


def detect_markers_many(images: Sequence[np.ndarray], config: Optional[DetectorConfig] = None,
                        rois: Optional[Sequence[Optional[Tuple[int, int, int, int]]]] = None
                        ) -> Tuple[Blobs, ...]:
    """Detect the markers of several images in one pass.

    Their regions of interest are stacked on one canvas, separated by dark rows wider than
    the local window, so every OpenCV and numpy step runs once for all of them (a stream
    keeps one ``MarkerDetector`` instead).
    """
    return MarkerDetector(config).detect_many(images, rois)


def match_to_reference(centroids: np.ndarray, reference: np.ndarray, gate_px: float
                       ) -> Tuple[np.ndarray, np.ndarray]:
    """Mutual nearest-neighbour matching with gating.

    Returns, per reference marker, the index of its blob (-1 when missing) and the pixel
    displacement blob - reference (zero when missing). A blob is matched only if it and the
    reference marker are each other's nearest and closer than ``gate_px``; extra blobs stay
    unmatched.
    """
    reference = np.asarray(reference, dtype=float)
    match = np.full(reference.shape[0], -1, dtype=np.int64)
    shift = np.zeros_like(reference)
    if len(centroids) == 0 or len(reference) == 0:
        return match, shift
    d2 = ((reference[:, None, :] - centroids[None, :, :]) ** 2).sum(axis=2)
    nearest_blob = d2.argmin(axis=1)
    nearest_ref = d2.argmin(axis=0)
    ok = (nearest_ref[nearest_blob] == np.arange(reference.shape[0])) & (
        d2[np.arange(reference.shape[0]), nearest_blob] <= gate_px * gate_px)
    match[ok] = nearest_blob[ok]
    shift[ok] = centroids[nearest_blob[ok]] - reference[ok]
    return match, shift
