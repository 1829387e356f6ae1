"""TacLink contact estimation from the two marker images (paper 001, Sec. II-B, III-B).

The paper's pipeline: binary image -> markers (``detector.py``) -> nodal displacement
d_i = x_i - x_i^o (Eq. 1) from both cameras (``inverse.py``, or a learned map from
``learned.py``) -> contact depth d_c = max |d_i| (Eq. 2) -> contacts, each with its location
and the force f_c = alpha_f d_c (Eq. 5) along the inward skin normal (``contacts.py``).

Bad input never reads as "no contact": an image of the wrong size or encoding, an all-dark
image, a frozen image (identical to the previous N frames) or too few markers found give a
``Status.FAULT`` result with one ``FaultReport`` (camera, fault, reason) per problem.

Hysteresis (Sec. IV-A: the depth signal "exhibited a hysteresis characteristic responsive only
to local skin deformations larger than 5 mm"): on loading a contact is reported from
``contact.contact_threshold`` (5 mm); once reported, it is held while its depth stays at or
above ``contact_release_threshold`` (unloading). A region counts as the held contact when it
shares a node with a contact of the previous frame; a new region elsewhere still needs the
loading threshold. With the release threshold equal to the contact threshold (the default)
there is no hysteresis. The state is per image stream: ``reset()`` clears it; a fault frame
leaves it as it was.
"""

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Optional, Protocol, Sequence, Tuple

import cv2
import numpy as np

from tactile_arm.taclink.camera import FisheyeCamera, taclink_cameras
from tactile_arm.taclink.contacts import ALPHA_F, Contact, ContactConfig, ContactExtractor
from tactile_arm.taclink.detector import Blobs, DetectorConfig, MarkerDetector
from tactile_arm.taclink.geometry import BarrelGeometry
from tactile_arm.taclink.inverse import GeometricInverse, InverseConfig
from tactile_arm.taclink.renderer import ENCODING

__all__ = ['ALPHA_F', 'Contact', 'ContactConfig', 'DepthModel', 'EstimatorConfig', 'Fault',
           'FaultReport', 'FrozenImageCheck', 'Status', 'TacLinkEstimate', 'TacLinkEstimator',
           'check_image']


class Status(Enum):
    """Outcome of one estimation."""

    NO_CONTACT = 'no_contact'
    CONTACT = 'contact'
    FAULT = 'fault'


class Fault(Enum):
    """Why a frame pair cannot be trusted."""

    WRONG_SIZE = 'wrong_size'
    WRONG_ENCODING = 'wrong_encoding'
    ALL_DARK = 'all_dark'
    FROZEN = 'frozen'
    TOO_FEW_MARKERS = 'too_few_markers'
    MALFORMED = 'malformed'          # a serialized image that cannot be read
    WRONG_FRAME = 'wrong_frame'      # not this camera's frame_id: another camera's image


@dataclass(frozen=True)
class FaultReport:
    """A fault of one camera's image."""

    camera: str
    fault: Fault
    reason: str


@dataclass(frozen=True)
class TacLinkEstimate:
    """Result of one frame pair.

    On a fault the contacts are empty and the depths NaN: the frame says nothing about touch.
    """

    status: Status
    contacts: Tuple[Contact, ...] = ()
    contact_depth: float = float('nan')      # m, d_c = max |d_i| over the skin (Eq. 2)
    nodal_depths: np.ndarray = field(default_factory=lambda: np.zeros(0))        # (N,) m
    nodal_displacements: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    observed: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    markers_found: Tuple[int, ...] = ()
    faults: Tuple[FaultReport, ...] = ()
    inertial_depth: float = 0.0     # m, the largest inward depth of the skin's own inertia
    #                                 taken off the depths read (``skin_inertia``), 0: none

    @property
    def ok(self) -> bool:
        return self.status is not Status.FAULT

    @property
    def reason(self) -> str:
        return '; '.join(f'{f.camera}: {f.reason}' for f in self.faults)

    @property
    def force(self) -> float:
        """Force of the deepest contact (Eq. 5); 0 without contact, nan on a fault."""
        if not self.ok:
            return float('nan')
        return max((c.force for c in self.contacts), default=0.0)


@dataclass(frozen=True)
class EstimatorConfig:
    """Parameters of the TacLink estimator."""

    contact: ContactConfig = field(default_factory=ContactConfig)
    inverse: InverseConfig = field(default_factory=InverseConfig)
    min_marker_fraction: float = 0.5         # of a camera's rest markers, else a fault
    min_bright_pixels: int = 20              # fewer bright pixels: an all-dark image
    frozen_frames: int = 5                   # identical to this many previous: frozen
    contact_release_threshold: Optional[float] = None   # m, unloading; None: no hysteresis

    def __post_init__(self) -> None:
        release = self.contact_release_threshold
        if release is not None and not (self.contact.node_threshold <= release
                                        <= self.contact.contact_threshold):
            raise ValueError('need node_threshold <= contact_release_threshold <= '
                             'contact_threshold')
        if not 0.0 < self.min_marker_fraction <= 1.0:
            raise ValueError('min_marker_fraction must be in (0, 1]')
        if self.min_bright_pixels < 0:
            raise ValueError('min_bright_pixels must be >= 0')
        if self.frozen_frames < 1:
            raise ValueError('frozen_frames must be >= 1')


class DepthModel(Protocol):
    """Blobs of both cameras -> nodal depths (N,) and which nodes were observed."""

    def nodal_depths(self, blobs: Sequence[Blobs]) -> Tuple[np.ndarray, np.ndarray]:
        ...


# --- image checks ---------------------------------------------------------------------------
def check_image(image: np.ndarray, width: int, height: int,
                encoding: Optional[str] = None) -> Optional[Tuple[Fault, str]]:
    """Return a fault and its reason if ``image`` is not a width x height mono8 image."""
    if encoding is not None and encoding != ENCODING:
        return Fault.WRONG_ENCODING, f'encoding {encoding!r}, expected {ENCODING!r}'
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 2:
        desc = f'{image.dtype} {image.shape}' if isinstance(image, np.ndarray) else \
            type(image).__name__
        return Fault.WRONG_ENCODING, f'image is {desc}, expected 2-D uint8 ({ENCODING})'
    if image.shape != (height, width):
        return Fault.WRONG_SIZE, (f'image is {image.shape[1]}x{image.shape[0]}, '
                                  f'expected {width}x{height}')
    return None


class FrozenImageCheck:
    """Frame-to-frame check: a camera is frozen when a frame equals the previous N frames."""

    def __init__(self, n_frames: int = 5) -> None:
        if n_frames < 1:
            raise ValueError('n_frames must be >= 1')
        self.n_frames = n_frames
        self._last: Optional[np.ndarray] = None
        self._repeats = 0

    def update(self, image: np.ndarray) -> bool:
        """Record a frame; True when it is identical to each of the previous n_frames.

        A frame that no one can change (a read-only view of ``bytes``, as a serialized
        message's pixels are) is kept as it is; any other is copied.
        """
        last = self._last
        middle = image.shape[0] // 2 if image.ndim else 0
        same = last is not None and last.shape == image.shape and last.dtype == image.dtype \
            and last[middle].tobytes() == image[middle].tobytes() \
            and cv2.norm(last, image, cv2.NORM_INF) == 0.0   # one row first: cheap
        if same:
            self._repeats += 1
        else:
            self._repeats = 0
            if _immutable(image):
                self._last = image
            elif last is None or not last.flags.writeable or last.shape != image.shape \
                    or last.dtype != image.dtype:
                self._last = image.copy()
            else:
                np.copyto(last, image)
        return self._repeats >= self.n_frames

    @property
    def repeats(self) -> int:
        return self._repeats

    def reset(self) -> None:
        self._last = None
        self._repeats = 0


def _immutable(image: np.ndarray) -> bool:
    """True for a read-only array whose memory is a ``bytes`` object (nobody can change it)."""
    if image.flags.writeable:
        return False
    base = image
    while isinstance(base, np.ndarray):
        base = base.base
    if isinstance(base, memoryview):
        base = base.obj
    return isinstance(base, bytes)


# --- the estimator --------------------------------------------------------------------------
class TacLinkEstimator:
    """Frame pair -> faults or nodal displacements, contact depth, contacts and forces."""

    def __init__(self, geometry: Optional[BarrelGeometry] = None,
                 cameras: Optional[Sequence[FisheyeCamera]] = None,
                 config: Optional[EstimatorConfig] = None,
                 detector_config: Optional[DetectorConfig] = None,
                 depth_model: Optional[DepthModel] = None) -> None:
        self.geometry = geometry or BarrelGeometry()
        self.cameras = tuple(cameras) if cameras is not None else taclink_cameras(self.geometry)
        self.config = config or EstimatorConfig()
        self.detector_config = detector_config or DetectorConfig()
        self._detector = MarkerDetector(self.detector_config)
        if depth_model is None:
            depth_model = GeometricInverse(self.geometry, self.cameras, self.config.inverse)
        self.depth_model = depth_model
        self.contacts = ContactExtractor(self.geometry, self.config.contact)
        self._frozen = [FrozenImageCheck(self.config.frozen_frames) for _ in self.cameras]
        self._held_nodes: frozenset = frozenset()     # nodes of the contacts reported last
        self._radial = self.geometry.radial_directions()
        self.expected_markers = tuple(
            self.geometry.n_per_ring * n for n in
            _rings_in_field(self.geometry, self.cameras, self.config.inverse.field_fraction))
        self.rois = tuple(_marker_roi(self.geometry, c) for c in self.cameras)

    def reset(self) -> None:
        """Forget the frame history: the frozen-image check and the held contacts."""
        for check in self._frozen:
            check.reset()
        self._held_nodes = frozenset()

    @property
    def release_threshold(self) -> float:
        """Depth (m) down to which a reported contact is held (unloading)."""
        release = self.config.contact_release_threshold
        return self.config.contact.contact_threshold if release is None else release

    @property
    def holding(self) -> bool:
        """True while contacts of the previous frame are held (hysteresis)."""
        return bool(self._held_nodes)

    def detect(self, images: Sequence[np.ndarray], encodings: Optional[Sequence[str]] = None,
               check_frozen: bool = True) -> Tuple[Tuple[Blobs, ...], Tuple[FaultReport, ...]]:
        """Check and detect both images; blobs per camera and the faults found."""
        if len(images) != len(self.cameras):
            raise ValueError(f'need {len(self.cameras)} images, got {len(images)}')
        faults = []
        empty = Blobs(np.zeros((0, 2)), np.zeros(0, dtype=np.int64), 0)
        blobs = [empty] * len(images)
        good = []
        for i, (cam, image) in enumerate(zip(self.cameras, images)):
            k = cam.intrinsics
            bad = check_image(image, k.width, k.height,
                              None if encodings is None else encodings[i])
            if bad is not None:
                faults.append(FaultReport(cam.name, *bad))
                continue
            if check_frozen and self._frozen[i].update(image):
                faults.append(FaultReport(cam.name, Fault.FROZEN,
                                          f'image identical to the previous '
                                          f'{self._frozen[i].repeats} frames'))
            good.append(i)
        found = self._detector.detect_many([images[i] for i in good],
                                           [self.rois[i] for i in good]) if good else ()
        for i, b in zip(good, found):
            blobs[i] = b
            name = self.cameras[i].name
            if b.bright_pixels < self.config.min_bright_pixels:
                faults.append(FaultReport(name, Fault.ALL_DARK,
                                          f'{b.bright_pixels} pixels above the threshold '
                                          f'{self.detector_config.threshold}'))
            elif len(b) < self.config.min_marker_fraction * self.expected_markers[i]:
                faults.append(FaultReport(name, Fault.TOO_FEW_MARKERS,
                                          f'{len(b)} markers found, expected about '
                                          f'{self.expected_markers[i]}'))
        return tuple(blobs), tuple(faults)

    def estimate(self, images: Sequence[np.ndarray], encodings: Optional[Sequence[str]] = None,
                 check_frozen: bool = True, inertial_depths: Optional[np.ndarray] = None
                 ) -> TacLinkEstimate:
        """Estimate from one frame of each camera (mono8 arrays).

        ``inertial_depths`` (N,), m: the depths the arm's motion alone makes in the skin at
        this frame (``skin_inertia.SkinInertia``); their inward part is taken off the depths
        read before d_c and the contacts (an outward one adds nothing).
        """
        blobs, faults = self.detect(images, encodings, check_frozen)
        found = tuple(len(b) for b in blobs)
        if faults:
            n = self.geometry.n_nodes
            return TacLinkEstimate(status=Status.FAULT, nodal_depths=np.full(n, np.nan),
                                   nodal_displacements=np.full((n, 3), np.nan),
                                   observed=np.zeros(n, dtype=bool), markers_found=found,
                                   faults=faults)
        depths, observed = self.depth_model.nodal_depths(blobs)
        if inertial_depths is None:
            return self.from_depths(depths, observed, found, hysteresis=True)
        inertial = np.maximum(np.asarray(inertial_depths, dtype=float), 0.0)
        if inertial.shape != depths.shape:
            raise ValueError(f'need {depths.size} inertial depths, got {inertial.size}')
        estimate = self.from_depths(depths - inertial, observed, found, hysteresis=True)
        return replace(estimate, inertial_depth=float(inertial.max()))

    def from_depths(self, depths: np.ndarray, observed: Optional[np.ndarray] = None,
                    markers_found: Tuple[int, ...] = (), hysteresis: bool = False
                    ) -> TacLinkEstimate:
        """Contacts of a nodal depth map (N,) (for a depth model or ground truth).

        ``hysteresis``: apply and update the loading/unloading state of this stream (as
        ``estimate`` does); otherwise the loading threshold alone, statelessly.
        """
        depths = np.maximum(np.asarray(depths, dtype=float), 0.0)
        if observed is None:
            observed = np.ones(depths.shape, dtype=bool)
        if hysteresis:
            contacts = self._held_contacts(depths)
        else:
            contacts = self.contacts.extract(depths)
        return TacLinkEstimate(
            status=Status.CONTACT if contacts else Status.NO_CONTACT, contacts=contacts,
            contact_depth=float(depths.max()),           # Eq. 2
            nodal_depths=depths,
            nodal_displacements=-depths[:, None] * self._radial,   # Eq. 1
            observed=observed, markers_found=markers_found)


    def _held_contacts(self, depths: np.ndarray) -> Tuple[Contact, ...]:
        """Contacts with hysteresis: held ones down to the release threshold."""
        loading = self.config.contact.contact_threshold
        release = self.release_threshold
        if not self._held_nodes or release >= loading:
            contacts = self.contacts.extract(depths)
        else:
            held = self._held_nodes
            contacts = tuple(c for c in self.contacts.extract(depths, release)
                             if c.depth >= loading or not held.isdisjoint(c.nodes))
        self._held_nodes = frozenset(n for c in contacts for n in c.nodes)
        return contacts


def _rings_in_field(geometry: BarrelGeometry, cameras: Sequence[FisheyeCamera],
                    field_fraction: float) -> Tuple[int, ...]:
    """Rings each camera sees at rest."""
    z = geometry.ring_z()
    ring_points = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
    return tuple(int(np.sum((ring_points - c.position) @ c.axis
                            <= field_fraction * geometry.length + 1e-9)) for c in cameras)


def _marker_roi(geometry: BarrelGeometry, camera: FisheyeCamera, margin_px: int = 8
                ) -> Tuple[int, int, int, int]:
    """(x0, y0, x1, y1) around the rest markers: indented markers only move inwards."""
    k = camera.intrinsics
    pixels, inside = camera.project(geometry.marker_rest_positions())
    pixels = pixels[inside]
    x0, y0 = np.floor(pixels.min(axis=0)).astype(int) - margin_px
    x1, y1 = np.ceil(pixels.max(axis=0)).astype(int) + margin_px + 1
    return (max(int(x0), 0), max(int(y0), 0), min(int(x1), k.width), min(int(y1), k.height))
