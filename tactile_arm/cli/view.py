"""tactile-arm view: the arm live in a web browser, beside a running graph (issue 12).

Runs the ``viewer`` node (``tactile_arm/nodes/viewer.py``) with ``config/viewer.yaml`` and the
options given here, in the foreground until Ctrl-C; the node prints the page's address. The same
node starts with a graph through the launch files' ``viewer:=true``. docs/viewer.md has what the
page shows and why viser.
"""

from typing import List

COMMAND = 'view'


def register(subparsers) -> None:
    p = subparsers.add_parser(
        COMMAND, help='serve a web page that shows the running arm live',
        description='Serve a local web page with the arm in 3D from its MJCF, the TacLink skin '
        'and the Kinotex taxels, the estimated and true contact forces, the gauge force, the '
        'TacLink camera images and live plots (f_c and the gauge, qd_c and qd_d, the '
        'controller\'s mode), drawn from the topics of a graph started beside it (e.g. '
        '`tactile-arm launch ur5e_taclink teleop:=true`). Nothing comes from the network: '
        'the page is served from the viser package.')
    p.add_argument('--scenario', default='', help='the graph\'s scenario: ur5e_taclink '
                   '(default), whole_arm_4dof or whole_arm_4dof_obstacle (whole_arm_collision)')
    p.add_argument('--link', default='', help='soft (default) or stiff, as the driver\'s')
    p.add_argument('--host', default='', help='address to serve on (default 127.0.0.1; '
                   '0.0.0.0 for every interface: the page has no authentication)')
    p.add_argument('--port', type=int, default=None, help='TCP port (default 8080; 0: a free '
                   'one; a taken one: the next free one)')
    p.add_argument('ros_args', nargs='*', metavar='name:=value',
                   help='more viewer parameters, e.g. rate_hz:=20 plot_joints:=elbow')


def viewer_args(args) -> List[str]:
    """The viewer executable's arguments for these options."""
    from tactile_arm.resources import config_path
    out = ['--ros-args', '--params-file', str(config_path('viewer.yaml'))]
    for name in ('scenario', 'link', 'host'):
        value = getattr(args, name)
        if value:
            out += ['-p', f'{name}:={value}']
    if args.port is not None:
        out += ['-p', f'port:={args.port}']
    for item in args.ros_args:
        if ':=' not in item:
            raise ValueError(f'{item!r}: want name:=value')
        out += ['-p', item]
    return out


def main(args) -> int:
    import sys
    from tactile_arm.cli.run import run_executable
    try:
        rest = viewer_args(args)
    except ValueError as exc:
        print(f'tactile-arm view: {exc}', file=sys.stderr)
        return 2
    return run_executable('viewer', rest)
