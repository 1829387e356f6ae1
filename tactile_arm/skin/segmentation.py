"""Contact regions by the paper's watershed rule and their centre of gravity (paper 000, Sec. 2).

The rule (Sec. 2): "departing from the local maximum, the new taxel is included into the
contact area only if within the 3x3 array surrounding it there is an other taxel of greater or
equal pressure intensity already included into the water stream". Then the contact point is the
centre of gravity of the region Omega (Eq. 1)::

    x_c = sum(x_i f_i) / sum(f_i),   y_c = sum(y_i f_i) / sum(f_i),   i in Omega

How the rule is made exact and deterministic here
-------------------------------------------------
- Seeds: every local maximum, i.e. every 8-connected plateau of equal intensity with no
  strictly greater 8-neighbour, whose intensity is >= ``min_peak_intensity``. A plateau is one
  seed (one region). Regions are labelled 1, 2, ... by decreasing peak intensity, ties by the
  first taxel of the plateau in row-major order.
- Growth: taxels are flooded from the top, highest intensity first (ties in row-major order). A
  taxel joins when one of its 8 neighbours is already in a region and has an intensity >= its
  own (the paper's rule). Taxels below ``noise_threshold`` never join.
- Watershed taxels (qualifying neighbours in several regions) join the region of their highest
  qualifying neighbour (steepest ascent: where the water comes from); ties go to the region with
  the smaller label. When a taxel is flooded, each of its strictly higher neighbours that drains
  to a seed is already placed: its ascending path to the seed runs through higher taxels.
- A taxel that drains only into a maximum too weak to seed a region stays unlabelled.

Table 1 of the paper
--------------------
Grid as printed: X = 43, 75, 106 mm; Y = 91, 113, 135, 157 mm; intensities (Y = 157 first)
``[0, 114, 190], [26, 1303, 755], [56, 859, 463], [553, 796, 0]``. The watershed from 1303 takes
all ten non-zero taxels. Eq. 1 on that grid gives sum(f) = 5115, sum(x f) = 406953,
sum(y f) = 607541, so x_c = 79.56 mm, y_c = 118.78 mm. The paper prints sum(x f) = 482985,
sum(y f) = 607541, x_c = 94.4, y_c = 118.8: the y sum and y_c agree with the grid; the x sum does
not. 482985 is exactly what the third column gives at X = 160 mm instead of the printed 106
(1408 * 160 = 225280), a transposition of digits, and x_c = 94.4 = 482985 / 5115 follows from it.
With the printed, nearly evenly spaced X coordinates the centre of gravity is x_c = 79.6 mm (next to the
1303 peak at X = 75 and pulled towards the heavier X = 106 column), not 94.4 mm.
"""

from dataclasses import dataclass
import functools
import heapq

import numpy as np


@functools.lru_cache(maxsize=16)
def _neighbour_table(shape: tuple[int, int]) -> tuple[tuple[int, ...], ...]:
    """Flat (row-major) indices of the 3x3 neighbourhood of each taxel, without itself."""
    n_rows, n_cols = shape
    table = []
    for r in range(n_rows):
        for c in range(n_cols):
            table.append(tuple((r + dr) * n_cols + c + dc
                               for dr in (-1, 0, 1) for dc in (-1, 0, 1)
                               if (dr, dc) != (0, 0)
                               and 0 <= r + dr < n_rows and 0 <= c + dc < n_cols))
    return tuple(table)


@dataclass(frozen=True)
class WatershedConfig:
    """Thresholds of the segmentation, in intensity counts."""

    noise_threshold: float = 20.0      # below it a taxel never joins (5 x the skin's noise std)
    min_peak_intensity: float = 40.0   # a local maximum below it seeds no region

    def __post_init__(self) -> None:
        if not self.noise_threshold > 0.0:
            raise ValueError('noise_threshold must be > 0 (zero-intensity taxels never join)')
        if not self.min_peak_intensity >= self.noise_threshold:
            raise ValueError('min_peak_intensity must be >= noise_threshold')


@dataclass(frozen=True)
class CentreOfGravity:
    """Eq. 1 with its sums, in the units of the coordinates (patch mm)."""

    x_c: float
    y_c: float
    sum_f: float
    sum_xf: float
    sum_yf: float


@dataclass(frozen=True)
class ContactRegion:
    """One contact region Omega and its centre of gravity."""

    label: int                        # 1, 2, ... by decreasing peak intensity
    seed: tuple[int, int]             # (row, col) of the local maximum (first plateau taxel)
    peak_intensity: float
    n_taxels: int
    mask: np.ndarray                  # bool (n_y, n_x)
    centre: CentreOfGravity

    @property
    def contact_point(self) -> tuple[float, float]:
        """``(x_c, y_c)`` in patch mm (Eq. 1)."""
        return (self.centre.x_c, self.centre.y_c)


def centre_of_gravity(intensity: np.ndarray, mask: np.ndarray, x_mm: np.ndarray,
                      y_mm: np.ndarray) -> CentreOfGravity:
    """Eq. 1 over the taxels in ``mask``: ``x_mm`` per column, ``y_mm`` per row."""
    f = np.where(mask, np.asarray(intensity, dtype=float), 0.0)
    x = np.asarray(x_mm, dtype=float)
    y = np.asarray(y_mm, dtype=float)
    if f.shape != (y.size, x.size):
        raise ValueError(f'intensity {f.shape} does not match {y.size} rows x {x.size} cols')
    sum_f = float(f.sum())
    if sum_f <= 0.0:
        raise ValueError('empty region: no positive intensity under the mask')
    sum_xf = float((f * x[None, :]).sum())
    sum_yf = float((f * y[:, None]).sum())
    return CentreOfGravity(sum_xf / sum_f, sum_yf / sum_f, sum_f, sum_xf, sum_yf)  # Eq. 1


class WatershedSegmenter:
    """The paper's watershed rule on a taxel image, then Eq. 1 per region."""

    def __init__(self, config: WatershedConfig = WatershedConfig()) -> None:
        self.config = config

    def local_maxima(self, intensity: np.ndarray) -> list[list[tuple[int, int]]]:
        """Plateaus that are local maxima above ``min_peak_intensity``, in label order."""
        f = self._check_image(intensity)
        plateaus = self._plateaus(f.ravel().tolist(), _neighbour_table(f.shape))
        return [[divmod(i, f.shape[1]) for i in p] for p in plateaus]

    def _plateaus(self, f: list[float],
                  neighbours: tuple[tuple[int, ...], ...]) -> list[list[int]]:
        visited = [False] * len(f)
        plateaus = []
        for i, level in enumerate(f):
            if visited[i] or level < self.config.min_peak_intensity:
                continue
            # Flood the 8-connected plateau of equal intensity around taxel i.
            members = [i]
            visited[i] = True
            is_max = True
            k = 0
            while k < len(members):
                for n in neighbours[members[k]]:
                    if f[n] > level:
                        is_max = False
                    elif f[n] == level and not visited[n]:
                        visited[n] = True
                        members.append(n)
                k += 1
            if is_max:
                plateaus.append(sorted(members))
        plateaus.sort(key=lambda p: (-f[p[0]], p[0]))
        return plateaus

    def segment(self, intensity: np.ndarray) -> np.ndarray:
        """Region labels (int32, same shape; 0 = no region) by the watershed rule."""
        return self._flood(self._check_image(intensity))[0]

    def contact_regions(self, intensity: np.ndarray, x_mm: np.ndarray,
                        y_mm: np.ndarray) -> list[ContactRegion]:
        """Segment, then the centre of gravity (Eq. 1) of each region in patch mm."""
        f = self._check_image(intensity)
        labels, plateaus = self._flood(f)
        regions = []
        for label, plateau in enumerate(plateaus, start=1):
            mask = labels == label
            regions.append(ContactRegion(
                label=label, seed=plateau[0], peak_intensity=float(f[plateau[0]]),
                n_taxels=int(mask.sum()), mask=mask,
                centre=centre_of_gravity(f, mask, x_mm, y_mm)))
        return regions

    def _flood(self, f_image: np.ndarray) -> tuple[np.ndarray, list[list[tuple[int, int]]]]:
        n_cols = f_image.shape[1]
        neighbours = _neighbour_table(f_image.shape)
        f = f_image.ravel().tolist()
        threshold = self.config.noise_threshold
        labels = [0] * len(f)
        heap: list[tuple[float, int]] = []
        plateaus = self._plateaus(f, neighbours)
        for label, plateau in enumerate(plateaus, start=1):
            for i in plateau:
                labels[i] = label
        for i, lab in enumerate(labels):
            if lab:
                for n in neighbours[i]:
                    if labels[n] == 0 and f[n] >= threshold:
                        heapq.heappush(heap, (-f[n], n))
        while heap:
            _, i = heapq.heappop(heap)  # highest intensity first, ties in row-major order
            if labels[i]:
                continue
            best = None  # (neighbour intensity, -label): highest neighbour, then smaller label
            for n in neighbours[i]:
                if labels[n] and f[n] >= f[i]:  # the paper's rule
                    key = (f[n], -labels[n])
                    if best is None or key > best:
                        best = key
            if best is None:
                continue  # pushed again if a qualifying neighbour joins later
            labels[i] = -best[1]
            for n in neighbours[i]:
                if labels[n] == 0 and f[n] >= threshold:
                    heapq.heappush(heap, (-f[n], n))
        label_image = np.asarray(labels, dtype=np.int32).reshape(f_image.shape)
        return label_image, [[divmod(i, n_cols) for i in p] for p in plateaus]

    @staticmethod
    def _check_image(intensity: np.ndarray) -> np.ndarray:
        f = np.asarray(intensity, dtype=float)
        if f.ndim != 2 or f.size == 0:
            raise ValueError(f'intensity must be a non-empty 2-D image, got shape {f.shape}')
        if not np.all(np.isfinite(f)):
            raise ValueError('intensity must be finite')
        return f
