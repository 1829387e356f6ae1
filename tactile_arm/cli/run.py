"""tactile-arm run: like `ros2 run tactile_arm <executable>`."""

import os
import sys
from pathlib import Path
from typing import List

from tactile_arm.resources import prefix_dir


def executable_path(name: str) -> Path:
    lib = prefix_dir() / 'lib' / 'tactile_arm'
    path = lib / name
    if not path.exists():
        known = sorted(p.name for p in lib.iterdir()) if lib.is_dir() else []
        raise FileNotFoundError(f'no executable {name!r} in {lib}; known: {", ".join(known)}')
    return path


def run_executable(name: str, args: List[str]) -> int:
    try:
        path = executable_path(name)
    except FileNotFoundError as exc:
        print(f'tactile-arm run: {exc}', file=sys.stderr)
        return 2
    os.execv(str(path), [str(path)] + list(args))
    return 0  # not reached
