"""Give a pip-installed prefix (the venv) the ament layout that colcon gives an install space.

colcon's ``setup.cfg`` puts the console scripts in ``<prefix>/lib/tactile_arm``; pip puts them in
``<prefix>/bin``. This links each of the distribution's console scripts into
``<prefix>/lib/tactile_arm`` so that ``tactile-arm run <executable>`` (and ``ros2 run``) find
them the same way in both.
"""

import sys
from importlib import metadata
from pathlib import Path


def link_executables(prefix: Path) -> list:
    """Link every console script of tactile_arm into ``prefix/lib/tactile_arm``."""
    dist = metadata.distribution('tactile_arm')
    lib_dir = prefix / 'lib' / 'tactile_arm'
    lib_dir.mkdir(parents=True, exist_ok=True)
    linked = []
    for entry in dist.entry_points:
        if entry.group != 'console_scripts':
            continue
        script = prefix / 'bin' / entry.name
        if not script.exists():
            raise FileNotFoundError(f'console script {script} is missing')
        target = lib_dir / entry.name
        if target.is_symlink() or target.exists():
            target.unlink()
        target.symlink_to(script)
        linked.append(entry.name)
    return sorted(linked)


def main() -> int:
    prefix = Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix).resolve()
    names = link_executables(prefix)
    print(f'install_layout: {len(names)} executables in {prefix / "lib" / "tactile_arm"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
