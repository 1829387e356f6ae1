"""Where the package's shared files (config/, models/, launch/) are.

Installed (colcon, or the README's venv with AMENT_PREFIX_PATH), they are in the ament share
directory; in a source checkout without an install they are beside the Python package.
"""

import os
from pathlib import Path

PACKAGE = 'tactile_arm'
_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def share_dir() -> Path:
    """The package's share directory (ament index first, then the source tree)."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if not prefix:
            continue
        marker = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
        if marker.is_file():
            return Path(prefix) / 'share' / PACKAGE
    if (_SOURCE_ROOT / 'package.xml').is_file():
        return _SOURCE_ROOT
    raise FileNotFoundError(
        f'package {PACKAGE!r} not found: set AMENT_PREFIX_PATH to its install prefix')


def prefix_dir() -> Path:
    """The install prefix holding lib/tactile_arm (the executables)."""
    share = share_dir()
    if share == _SOURCE_ROOT:
        raise FileNotFoundError('no install prefix: the package is used from its source tree')
    return share.parent.parent


def model_path(name: str) -> Path:
    path = share_dir() / 'models' / f'{name}.xml'
    if not path.is_file():
        raise FileNotFoundError(f'no MJCF model {name!r} at {path}')
    return path


def config_path(name: str) -> Path:
    path = share_dir() / 'config' / name
    if not path.is_file():
        raise FileNotFoundError(f'no config file {name!r} at {path}')
    return path


def launch_path(name: str) -> Path:
    path = share_dir() / 'launch' / f'{name}.launch.yaml'
    if not path.is_file():
        raise FileNotFoundError(f'no launch file {name!r} at {path}')
    return path
