"""Kinotex-like taxel array: contact forces -> 6x10 intensity image (paper 000, Sec. 2).

The paper's skin (Tsetserukou et al. 2008, Sec. 2): a Kinotex optical tactile sensor whose
taxels are "displaced with 21.5 mm in X and 22 mm in Y direction" and "make up 6x10 array";
Table 1 shows integer pressure intensities up to 1303 for one contact.

Image layout (the contract with the nodes and the estimator)
-----------------------------------------------------------
- ``image[row, col]``, shape ``(n_y, n_x) = (10, 6)``: **rows are the Y index** (10 taxels,
  22 mm pitch) and **columns are the X index** (6 taxels, 21.5 mm pitch), as Table 1 is laid out
  (Y down the side, X along the bottom). Row 0 is the smallest y, column 0 the smallest x.
  As a ``sensor_msgs/Image``: height 10, width 6, encoding ``mono16``, step 12, row-major.
- Patch millimetres: origin at the patch corner, taxel centres at
  ``x_i = (i + 0.5) * 21.5`` (i = 0..5: 10.75 .. 118.25 mm) and
  ``y_j = (j + 0.5) * 22.0`` (j = 0..9: 11.0 .. 209.0 mm); the patch spans 129 x 220 mm.
  The corner origin is our choice (the paper does not say where its origin is).

Model and where each number comes from
--------------------------------------
1. Spread by the elastic cover. A normal force ``F_k`` at ``contact_point`` ``(x_k, y_k)``
   loads each taxel by ``F_k * A_cell * K(r)`` where ``A_cell = pitch_x * pitch_y`` and ``K`` is
   a kernel of unit integral (1/mm^2), sampled at the taxel centre:

   - ``'gaussian'`` (default): ``K = exp(-r^2 / (2 s^2)) / (2 pi s^2)``, ``s = spread_mm``.
   - ``'boussinesq'``: vertical stress at depth ``h = spread_mm`` under a point load on an
     elastic half-space, ``K = 3 h^3 / (2 pi (r^2 + h^2)^(5/2))`` (heavier tails).

   ``spread_mm = 15`` is an assumption: a foam and cover of about 15 mm, so that one point load
   reaches the 8 neighbours (Gaussian weight exp(-22^2 / (2 * 15^2)) = 0.34 one pitch away),
   as Table 1 shows intensity one and two pitches from the peak. A least-squares fit of one
   sampled Gaussian to Table 1 gives s ~ 21 mm (rms residual ~245 counts: the printed image is
   irregular and its probe has a finite size), so 15 mm is at the narrow side. With
   s >= 0.5 pitch the centre of gravity (Eq. 1) of the sampled kernel has a negligible
   grid bias.
2. Sensitivity: ``counts_per_newton = 500`` intensity counts per newton of taxel load
   (assumption). With this scale, the sum of the image is about 500 counts per newton of
   contact force for a contact well inside the patch; Table 1's image (sum 5115) would be a
   ~10 N contact.
3. Range and quantisation: 12-bit intensities 0..4095 (assumption: Table 1's peak of 1303 does
   not fit in 10 bits, so the paper's images have at least 11 bits; 12 is the smallest common
   width above). One taxel saturates at 4095 / 500 = 8.2 N of load (about 25 N of contact
   force centred on a taxel with s = 15 mm). Values are rounded to the nearest count and
   clipped to [0, 4095] (a hard clip, assumption).
4. Noise: additive Gaussian, ``noise_std_counts = 4`` (about 0.1 % of full scale,
   assumption), from a seeded ``numpy.random.Generator``, added before quantisation.

Not modelled: contact area (pass several points for a wide contact), shear, the curvature of
the link (the node maps the link surface to patch millimetres), hysteresis and time response.
"""

from dataclasses import dataclass

import numpy as np

SPREAD_MODELS = ('gaussian', 'boussinesq')


@dataclass(frozen=True)
class TaxelArrayConfig:
    """Parameters of one Kinotex-like patch; defaults as documented in the module docstring."""

    n_x: int = 6                      # taxels along X (paper Sec. 2: 6x10 array)
    n_y: int = 10                     # taxels along Y
    pitch_x_mm: float = 21.5          # paper Sec. 2
    pitch_y_mm: float = 22.0          # paper Sec. 2
    spread_model: str = 'gaussian'    # 'gaussian' or 'boussinesq'
    spread_mm: float = 15.0           # Gaussian sigma or Boussinesq depth (assumption)
    counts_per_newton: float = 500.0  # intensity counts per N of taxel load (assumption)
    intensity_bits: int = 12          # 0..4095 (assumption, Table 1 needs >= 11 bits)
    noise_std_counts: float = 4.0     # additive Gaussian noise (assumption)
    seed: int | None = 0              # seed of the noise generator

    def __post_init__(self) -> None:
        if self.n_x < 1 or self.n_y < 1:
            raise ValueError('need n_x >= 1 and n_y >= 1')
        if not (self.pitch_x_mm > 0.0 and self.pitch_y_mm > 0.0):
            raise ValueError('taxel pitches must be > 0 mm')
        if self.spread_model not in SPREAD_MODELS:
            raise ValueError(f'spread_model must be one of {SPREAD_MODELS}, '
                             f'got {self.spread_model!r}')
        if not self.spread_mm > 0.0:
            raise ValueError('spread_mm must be > 0')
        if not self.counts_per_newton > 0.0:
            raise ValueError('counts_per_newton must be > 0')
        if not 1 <= self.intensity_bits <= 16:
            raise ValueError('intensity_bits must be in 1..16 (the image is uint16)')
        if not self.noise_std_counts >= 0.0:
            raise ValueError('noise_std_counts must be >= 0')

    @property
    def max_intensity(self) -> int:
        """Largest intensity code (4095 for 12 bits): the saturation level."""
        return (1 << self.intensity_bits) - 1

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape ``(rows, cols) = (n_y, n_x)``."""
        return (self.n_y, self.n_x)

    @property
    def size_mm(self) -> tuple[float, float]:
        """Patch size ``(x, y)`` in mm (129 x 220 mm by default)."""
        return (self.n_x * self.pitch_x_mm, self.n_y * self.pitch_y_mm)


class TaxelArray:
    """One taxel patch: ``intensity(contact_points, normal_forces)`` -> uint16 image (10, 6)."""

    def __init__(self, config: TaxelArrayConfig = TaxelArrayConfig(),
                 rng: np.random.Generator | None = None) -> None:
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng(config.seed)
        self.taxel_x_mm = (np.arange(config.n_x) + 0.5) * config.pitch_x_mm
        self.taxel_y_mm = (np.arange(config.n_y) + 0.5) * config.pitch_y_mm

    def taxel_centres_mm(self) -> np.ndarray:
        """Centres of all taxels in mm, shape ``(n_y, n_x, 2)``: ``[..., 0]`` x, ``[..., 1]`` y."""
        xx, yy = np.meshgrid(self.taxel_x_mm, self.taxel_y_mm)
        return np.stack([xx, yy], axis=-1)

    def kernel(self, r2_mm2: np.ndarray) -> np.ndarray:
        """Spread kernel K of unit integral (1/mm^2) at squared distance ``r2_mm2`` (mm^2)."""
        s = self.config.spread_mm
        if self.config.spread_model == 'gaussian':
            return np.exp(-r2_mm2 / (2.0 * s * s)) / (2.0 * np.pi * s * s)
        return 3.0 * s ** 3 / (2.0 * np.pi * (r2_mm2 + s * s) ** 2.5)

    def taxel_load(self, contact_points: np.ndarray, normal_forces: np.ndarray) -> np.ndarray:
        """Noise-free load on each taxel in N, shape ``(n_y, n_x)``, before range and ADC.

        ``contact_points``: ``(k, 2)`` patch millimetres ``(x, y)``; ``normal_forces``:
        ``(k,)`` N, >= 0 (pressing). Loads of several contacts add up (linear cover).
        """
        points, forces = self._check_contacts(contact_points, normal_forces)
        cell_area = self.config.pitch_x_mm * self.config.pitch_y_mm
        dx = self.taxel_x_mm[None, None, :] - points[:, 0, None, None]
        dy = self.taxel_y_mm[None, :, None] - points[:, 1, None, None]
        shares = cell_area * self.kernel(dx * dx + dy * dy)  # (k, n_y, n_x)
        return np.tensordot(forces, shares, axes=1)

    def intensity(self, contact_points: np.ndarray, normal_forces: np.ndarray) -> np.ndarray:
        """Intensity image (uint16, ``(n_y, n_x)``): load -> counts + noise -> round -> clip."""
        counts = self.config.counts_per_newton * self.taxel_load(contact_points, normal_forces)
        if self.config.noise_std_counts > 0.0:
            counts = counts + self.rng.normal(0.0, self.config.noise_std_counts, counts.shape)
        return np.clip(np.rint(counts), 0, self.config.max_intensity).astype(np.uint16)

    def saturated(self, image: np.ndarray) -> np.ndarray:
        """Boolean mask of the taxels at the top of the range (their load is unknown above)."""
        return np.asarray(image) >= self.config.max_intensity

    def load_from_intensity(self, image: np.ndarray) -> np.ndarray:
        """Inverse of the sensitivity: taxel load in N (float), ignoring noise and clipping."""
        return np.asarray(image, dtype=float) / self.config.counts_per_newton

    def _check_contacts(self, contact_points: np.ndarray,
                        normal_forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(contact_points, dtype=float).reshape(-1, 2)
        forces = np.asarray(normal_forces, dtype=float).reshape(-1)
        if points.shape[0] != forces.shape[0]:
            raise ValueError(f'{points.shape[0]} contact points but {forces.shape[0]} forces')
        if not (np.all(np.isfinite(points)) and np.all(np.isfinite(forces))):
            raise ValueError('contact points and forces must be finite')
        if np.any(forces < 0.0):
            raise ValueError('normal forces must be >= 0 (the skin senses pressing only)')
        return points, forces
