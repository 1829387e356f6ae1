"""Wide-angle camera model of the two TacLink cameras (paper 001, Sec. II-A).

Each camera sits on the barrel axis at one end of the skin and looks along the axis: cam0 at
z = 0 looking +z, cam1 at z = ``length`` looking -z (link frame of ``geometry.py``). The lens is
the equidistant fisheye (Kannala-Brandt) model of OpenCV's ``cv2.fisheye`` and of ROS's
``equidistant`` distortion model:

    theta = angle between the ray and the optical axis
    theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
    u = fx theta_d cos(psi) + cx,  v = fy theta_d sin(psi) + cy

where psi is the ray's azimuth about the optical axis. Written with ``atan2`` it also holds for
rays at or beyond 90 degrees, where OpenCV's ``atan(r)`` form does not.

Optical frame (REP 103 camera convention): +z forward along the optical axis. cam0's optical
axes are the link axes; cam1 is turned half a turn about the link x axis (x kept, y and z
flipped). The intrinsics load from and save to a ROS camera_info YAML calibration file.
"""

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Optional, Tuple, Union

import numpy as np
import yaml

from tactile_arm.taclink.geometry import BarrelGeometry

DISTORTION_MODEL = 'equidistant'
# Default lens: at 320x240 the nearest ring (about 79 deg off axis) fits inside the image
# height; a mildly negative k1 (a real fisheye's compression towards the rim) leaves more
# pixels for the dense middle rings.
DEFAULT_WIDTH = 320
DEFAULT_HEIGHT = 240
DEFAULT_FOCAL_PX_AT_240 = 94.0
DEFAULT_DISTORTION = (-0.06, 0.0, 0.0, 0.0)
_NEWTON_ITERATIONS = 8


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsics of one fisheye camera, as in a ROS camera_info calibration file."""

    width: int = DEFAULT_WIDTH
    height: int = DEFAULT_HEIGHT
    fx: float = DEFAULT_FOCAL_PX_AT_240
    fy: float = DEFAULT_FOCAL_PX_AT_240
    cx: float = (DEFAULT_WIDTH - 1) / 2.0
    cy: float = (DEFAULT_HEIGHT - 1) / 2.0
    distortion: Tuple[float, float, float, float] = DEFAULT_DISTORTION
    camera_name: str = 'taclink_cam'
    distortion_model: str = DISTORTION_MODEL

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f'image size must be positive, got {self.width}x{self.height}')
        if self.fx <= 0.0 or self.fy <= 0.0:
            raise ValueError(f'focal lengths must be positive, got fx={self.fx} fy={self.fy}')
        if self.distortion_model != DISTORTION_MODEL:
            raise ValueError(f'distortion_model must be {DISTORTION_MODEL!r}, '
                             f'got {self.distortion_model!r}')
        if len(self.distortion) != 4:
            raise ValueError('equidistant distortion needs 4 coefficients k1..k4')
        object.__setattr__(self, 'distortion', tuple(float(k) for k in self.distortion))

    @property
    def camera_matrix(self) -> np.ndarray:
        """K (3x3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def projection_matrix(self) -> np.ndarray:
        """P (3x4) of the unrectified monocular camera: [K | 0]."""
        return np.hstack([self.camera_matrix, np.zeros((3, 1))])

    def scaled(self, width: int, height: int) -> 'CameraIntrinsics':
        """Return the same lens on a sensor of another resolution (pixel pitch scales)."""
        sx = width / self.width
        sy = height / self.height
        return replace(self, width=int(width), height=int(height), fx=self.fx * sx,
                       fy=self.fy * sy, cx=(self.cx + 0.5) * sx - 0.5,
                       cy=(self.cy + 0.5) * sy - 0.5)

    def distort(self, theta: np.ndarray) -> np.ndarray:
        """theta_d(theta) of the Kannala-Brandt polynomial."""
        k1, k2, k3, k4 = self.distortion
        t2 = theta * theta
        return theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))

    @cached_property
    def theta_max(self) -> float:
        """Largest off-axis angle (rad, at most pi) up to which the lens is monotonic."""
        theta = np.linspace(0.0, np.pi, 20001)
        rising = np.diff(self.distort(theta)) > 0.0
        return float(np.pi if rising.all() else theta[int(np.argmin(rising))])

    def undistort(self, theta_d: np.ndarray) -> np.ndarray:
        """Invert theta_d(theta) by Newton's method (vectorised); NaN past theta_max."""
        k1, k2, k3, k4 = self.distortion
        theta = np.array(theta_d, dtype=float, copy=True)
        if not any(self.distortion):
            return np.where(theta <= np.pi, theta, np.nan)
        beyond = theta > self.distort(self.theta_max)
        theta = np.where(beyond, 0.0, theta)
        for _ in range(_NEWTON_ITERATIONS):
            t2 = theta * theta
            f = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - theta_d
            df = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)))
            theta -= f / df
        return np.where(beyond, np.nan, theta)

    # --- ROS camera_info YAML -----------------------------------------------------------
    def to_camera_info_dict(self) -> dict:
        """Return the calibration in the ROS camera_info YAML layout."""
        return {
            'image_width': int(self.width),
            'image_height': int(self.height),
            'camera_name': self.camera_name,
            'camera_matrix': _ros_matrix(self.camera_matrix),
            'distortion_model': self.distortion_model,
            'distortion_coefficients': _ros_matrix(np.array([self.distortion])),
            'rectification_matrix': _ros_matrix(np.eye(3)),
            'projection_matrix': _ros_matrix(self.projection_matrix),
        }

    @classmethod
    def from_camera_info_dict(cls, info: dict) -> 'CameraIntrinsics':
        """Read a ROS camera_info YAML mapping; refuses other distortion models."""
        try:
            k = np.asarray(info['camera_matrix']['data'], dtype=float).reshape(3, 3)
            d = [float(x) for x in info['distortion_coefficients']['data']]
            width = int(info['image_width'])
            height = int(info['image_height'])
            model = str(info.get('distortion_model', DISTORTION_MODEL))
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f'not a camera_info calibration: {error}') from error
        if abs(k[0, 1]) > 1e-12:
            raise ValueError('skewed camera matrices are not supported')
        return cls(width=width, height=height, fx=k[0, 0], fy=k[1, 1], cx=k[0, 2], cy=k[1, 2],
                   distortion=tuple(d), camera_name=str(info.get('camera_name', 'taclink_cam')),
                   distortion_model=model)

    def save_yaml(self, path: Union[str, Path]) -> None:
        Path(path).write_text(yaml.safe_dump(self.to_camera_info_dict(), sort_keys=False))

    @classmethod
    def load_yaml(cls, path: Union[str, Path]) -> 'CameraIntrinsics':
        return cls.from_camera_info_dict(yaml.safe_load(Path(path).read_text()))


def _ros_matrix(m: np.ndarray) -> dict:
    m = np.atleast_2d(np.asarray(m, dtype=float))
    return {'rows': int(m.shape[0]), 'cols': int(m.shape[1]),
            'data': [float(x) for x in m.ravel()]}


@dataclass(frozen=True, eq=False)
class FisheyeCamera:
    """A calibrated fisheye camera with its pose in the link frame.

    ``rotation`` maps optical-frame vectors to link-frame vectors; ``position`` is the optical
    centre in the link frame.
    """

    intrinsics: CameraIntrinsics
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, 'position', np.asarray(self.position, dtype=float).reshape(3))
        rot = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9):
            raise ValueError('rotation must be orthonormal')
        object.__setattr__(self, 'rotation', rot)

    @property
    def name(self) -> str:
        return self.intrinsics.camera_name

    @property
    def axis(self) -> np.ndarray:
        """Unit optical axis in the link frame."""
        return self.rotation[:, 2].copy()

    def link_to_camera(self, points: np.ndarray) -> np.ndarray:
        """Points (N, 3) from the link frame to the optical frame."""
        return (np.asarray(points, dtype=float) - self.position) @ self.rotation

    def off_axis_angle(self, points: np.ndarray) -> np.ndarray:
        """Return the angle theta (rad) between each link-frame point's ray and the axis."""
        pc = self.link_to_camera(points)
        return np.arctan2(np.hypot(pc[:, 0], pc[:, 1]), pc[:, 2])

    def project(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of link-frame points (N, 3), and a mask of those inside the image.

        A point at the optical centre projects to the principal point.
        """
        pc = self.link_to_camera(np.atleast_2d(points))
        return self.project_camera_frame(pc)

    def project_camera_frame(self, pc: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) and in-image mask of optical-frame points (N, 3)."""
        k = self.intrinsics
        rho = np.hypot(pc[:, 0], pc[:, 1])
        theta = np.arctan2(rho, pc[:, 2])
        scale = np.divide(k.distort(theta), rho, out=np.zeros_like(rho), where=rho > 1e-15)
        u = k.fx * scale * pc[:, 0] + k.cx
        v = k.fy * scale * pc[:, 1] + k.cy
        pixels = np.stack([u, v], axis=1)
        inside = (u >= -0.5) & (u <= k.width - 0.5) & (v >= -0.5) & (v <= k.height - 0.5)
        return pixels, inside

    def back_project(self, pixels: np.ndarray) -> np.ndarray:
        """Return unit rays (N, 3) in the optical frame through pixels (N, 2).

        Rays are NaN outside the lens's image circle (past theta_max).
        """
        k = self.intrinsics
        px = np.atleast_2d(np.asarray(pixels, dtype=float))
        xd = (px[:, 0] - k.cx) / k.fx
        yd = (px[:, 1] - k.cy) / k.fy
        theta_d = np.hypot(xd, yd)
        theta = k.undistort(theta_d)
        s = np.divide(np.sin(theta), theta_d, out=np.ones_like(theta_d), where=theta_d > 1e-15)
        return np.stack([xd * s, yd * s, np.cos(theta)], axis=1)

    def back_project_link(self, pixels: np.ndarray) -> np.ndarray:
        """Return unit rays (N, 3) in the link frame through pixels (N, 2), from position."""
        return self.back_project(pixels) @ self.rotation.T


def default_intrinsics(name: str, width: int = DEFAULT_WIDTH,
                       height: int = DEFAULT_HEIGHT) -> CameraIntrinsics:
    """Return the default TacLink lens on a ``width`` x ``height`` sensor.

    The focal length scales with the smaller image side, so the image circle keeps its
    place at any resolution and aspect ratio.
    """
    f = DEFAULT_FOCAL_PX_AT_240 * min(width, height) / 240.0
    return CameraIntrinsics(width=int(width), height=int(height), fx=f, fy=f,
                            cx=(width - 1) / 2.0, cy=(height - 1) / 2.0,
                            distortion=DEFAULT_DISTORTION, camera_name=name)


Pose = Tuple[np.ndarray, np.ndarray]


def camera_poses(geometry: BarrelGeometry) -> Tuple[Pose, Pose]:
    """Return (position, rotation) of cam0 and cam1 in the link frame."""
    cam0 = (np.zeros(3), np.eye(3))
    cam1 = (np.array([0.0, 0.0, geometry.length]), np.diag([1.0, -1.0, -1.0]))
    return cam0, cam1


def taclink_cameras(geometry: Optional[BarrelGeometry] = None,
                    intrinsics: Optional[Tuple[CameraIntrinsics, CameraIntrinsics]] = None,
                    width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT
                    ) -> Tuple[FisheyeCamera, FisheyeCamera]:
    """cam0 (z = 0, looking +z) and cam1 (z = length, looking -z) with their intrinsics."""
    geometry = geometry or BarrelGeometry()
    if intrinsics is None:
        intrinsics = (default_intrinsics('taclink_cam0', width, height),
                      default_intrinsics('taclink_cam1', width, height))
    (p0, r0), (p1, r1) = camera_poses(geometry)
    return (FisheyeCamera(intrinsics[0], p0, r0), FisheyeCamera(intrinsics[1], p1, r1))
