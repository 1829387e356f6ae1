"""tactile-arm: the command-line tool (stands in for ros2 run / launch / topic / bag here).

Each sub-command lives in its own module and is imported only when used, so ``--help`` is fast.
"""

import argparse
import importlib
import os
import sys
from typing import List, Optional

from tactile_arm.processes import ensure_ament_prefix


def _add_run(sub) -> None:
    p = sub.add_parser('run', help='run one executable of the package, like `ros2 run`',
                       description='Run an executable of tactile_arm (from '
                       '<prefix>/lib/tactile_arm), passing the rest of the line to it, e.g. '
                       '`tactile-arm run arm_driver --ros-args -p mode:=lockstep`.')
    p.add_argument('executable', help='node executable, e.g. arm_driver')
    p.add_argument('args', nargs=argparse.REMAINDER, help='arguments, e.g. --ros-args ...')


def _add_launch(sub) -> None:
    p = sub.add_parser('launch', help='start a scenario\'s nodes as separate processes',
                       description='Start the nodes of launch/<scenario>.launch.yaml as separate '
                       'processes with their config/ parameters; logs are prefixed and coloured; '
                       'Ctrl-C or SIGTERM stops them all; exits non-zero naming a node that dies.')
    p.add_argument('scenario', help='launch file name, e.g. ur5e_taclink or whole_arm_4dof')
    p.add_argument('launch_args', nargs='*', metavar='name:=value',
                   help='launch arguments declared by the file')
    p.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                   help='override one node parameter (repeatable)')
    p.add_argument('--color', choices=('auto', 'always', 'never'), default='auto')
    p.add_argument('--dry-run', action='store_true', help='print the commands and exit')
    p.add_argument('--record', default='', metavar='DIR',
                   help='record every topic of the run to the rosbag2 directory DIR (a '
                   '`tactile-arm bag record -a` process started before the nodes, stopped after '
                   'them)')
    p.add_argument('--record-compression', choices=('none', 'zstd', 'lz4'), default='none',
                   help='chunk compression of --record')
    p.add_argument('--duration', type=float, default=0.0, metavar='S',
                   help='stop everything after S seconds of wall time (0: run until Ctrl-C)')
    p.add_argument('--compose', default='', metavar='NODES',
                   help='run these nodes (comma-separated names, or "sensing": every node but '
                   'arm_driver) in one process on one executor (the `container` executable) '
                   'instead of one process each')


def _add_topic(sub) -> None:
    p = sub.add_parser('topic', help='list, echo, hz, pub on the live graph',
                       description='Inspect topics of the live ROS 2 graph.')
    tsub = p.add_subparsers(dest='topic_cmd', required=True, metavar='{list,echo,hz,pub}')
    lp = tsub.add_parser('list', help='topics and their types',
                         description='List the topics of the live graph.')
    lp.add_argument('-t', '--show-types', action='store_true')
    lp.add_argument('--spin-time', type=float, default=2.0, help='discovery time (s)')
    ep = tsub.add_parser('echo', help='print messages of a topic',
                         description='Print the messages of a topic, decoded by type name.')
    ep.add_argument('topic')
    ep.add_argument('--once', action='store_true', help='print one message and exit')
    ep.add_argument('--count', type=int, default=0, help='exit after N messages')
    ep.add_argument('--field', default='', help='print only this field, e.g. position or '
                    'header.stamp.sec or position[0]')
    ep.add_argument('--timeout', type=float, default=0.0,
                    help='exit with code 1 if nothing arrives within this many seconds')
    ep.add_argument('--full-length', action='store_true', help='print long arrays whole')
    ep.add_argument('--qos-reliability', choices=('auto', 'reliable', 'best_effort'),
                    default='auto')
    hp = tsub.add_parser('hz', help='message rate of a topic',
                         description='Print the rate of a topic (no decoding).')
    hp.add_argument('topic')
    hp.add_argument('--window', type=int, default=10000)
    hp.add_argument('--duration', type=float, default=0.0, help='stop after S seconds')
    hp.add_argument('--json', default='', help='write the final figures to FILE')
    pp = tsub.add_parser('pub', help='publish a message',
                         description='Publish a message given as YAML, e.g. '
                         '`tactile-arm topic pub /joint_velocity_controller/commands '
                         'std_msgs/msg/Float64MultiArray "{data: [0.1, 0, 0, 0, 0, 0]}" -r 100`.')
    pp.add_argument('topic')
    pp.add_argument('type', help='e.g. std_msgs/msg/Float64MultiArray')
    pp.add_argument('values', nargs='?', default='{}', help='YAML mapping of fields')
    pp.add_argument('-r', '--rate', type=float, default=1.0)
    pp.add_argument('-1', '--once', action='store_true')
    pp.add_argument('-t', '--times', type=int, default=0, help='publish N times and exit')
    pp.add_argument('--wait-matching', type=float, default=5.0,
                    help='seconds to wait for a subscriber before publishing')


def _add_service(sub) -> None:
    p = sub.add_parser('service', help='call a service',
                       description='Call a service of the live graph.')
    ssub = p.add_subparsers(dest='service_cmd', required=True, metavar='{call}')
    cp = ssub.add_parser('call', help='call a service once',
                         description='Call a service, e.g. `tactile-arm service call '
                         '/arm_driver/reset_protective_stop std_srvs/srv/Trigger`.')
    cp.add_argument('service')
    cp.add_argument('type')
    cp.add_argument('values', nargs='?', default='{}')
    cp.add_argument('--timeout', type=float, default=10.0)


def _add_param(sub) -> None:
    p = sub.add_parser('param', help='get, set or describe a node parameter',
                       description='Parameters of a running node.')
    psub = p.add_subparsers(dest='param_cmd', required=True, metavar='{get,set,describe,specs}')
    for name in ('get', 'describe'):
        q = psub.add_parser(name, help=f'{name} a parameter', description=f'{name} a parameter')
        q.add_argument('node')
        q.add_argument('name')
    q = psub.add_parser('set', help='set a parameter (refused with a reason if bad)',
                        description='Set a parameter; a refused value prints the reason and '
                        'exits 1.')
    q.add_argument('node')
    q.add_argument('name')
    q.add_argument('value', help='YAML value, e.g. 0.5 or true')
    q = psub.add_parser('specs', help='list a node\'s parameter specs (no graph needed)',
                        description='List names, defaults, ranges and descriptions.')
    q.add_argument('node', help='e.g. arm_driver')


def _add_bench(sub) -> None:
    p = sub.add_parser('bench', help='benchmarks that print figures',
                       description='Benchmarks; each prints its figures and can write JSON.')
    bsub = p.add_subparsers(dest='bench_cmd', required=True)
    for plugin in _plugins('register_bench'):
        plugin.register_bench(bsub)


def _add_demo(sub) -> None:
    from tactile_arm.cli.demo import add_parser
    add_parser(sub)


def _cli_modules():
    """The modules of tactile_arm.cli (imported once; they import heavy things lazily)."""
    import pkgutil
    import tactile_arm.cli as pkg
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name != 'main':
            yield importlib.import_module(f'tactile_arm.cli.{info.name}')


def _plugins(attribute: str):
    """Sub-command modules: ``register(subparsers)``, ``COMMAND`` and ``main(args) -> int``;
    benchmark modules: ``register_bench(bench_subparsers)`` setting ``bench_main``."""
    return [m for m in _cli_modules() if hasattr(m, attribute)]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='tactile-arm',
        description='Simulated whole-body tactile robot arm (ROS 2 Jazzy): run nodes, launch '
        'scenarios, inspect topics, run benchmarks and the demo.')
    sub = parser.add_subparsers(dest='command', required=True,
                                metavar='COMMAND')
    _add_run(sub)
    _add_launch(sub)
    _add_topic(sub)
    _add_service(sub)
    _add_param(sub)
    _add_bench(sub)
    _add_demo(sub)
    for plugin in _plugins('register'):
        plugin.register(sub)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """The command line; output piped into a reader that closes early (``| head``) ends the
    command quietly with exit 0, as ``ros2`` commands do, instead of a BrokenPipeError."""
    try:
        code = _dispatch(argv)
        sys.stdout.flush()          # a pipe's buffered output: written here, not at exit
        return code
    except BrokenPipeError:
        return _reader_gone()


def _reader_gone() -> int:
    # the interpreter flushes stdout once more at exit: point it at /dev/null so that this
    # flush does not raise again (the recipe of the Python docs, 'Note on SIGPIPE')
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 0


def _dispatch(argv: Optional[List[str]]) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ['launch']:
        # Ctrl-C while the CLI still imports its sub-commands (seconds on a loaded machine)
        # is a stop request too: launch then starts nothing and exits 0, without a traceback
        from tactile_arm.stopping import PROCESS_STOP
        PROCESS_STOP.install()
    ensure_ament_prefix()
    args = build_parser().parse_args(argv)
    if args.command == 'run':
        from tactile_arm.cli.run import run_executable
        return run_executable(args.executable, args.args)
    if args.command == 'launch':
        from tactile_arm.cli.launch import launch_main
        return launch_main(args)
    if args.command == 'topic':
        from tactile_arm.cli import topic
        return topic.main(args)
    if args.command == 'service':
        from tactile_arm.cli import topic
        return topic.service_call(args)
    if args.command == 'param':
        from tactile_arm.cli import param
        return param.main(args)
    if args.command == 'bench':
        return args.bench_main(args)
    if args.command == 'demo':
        from tactile_arm.cli.demo import demo_main
        return demo_main(args)
    for plugin in _plugins('register'):
        if getattr(plugin, 'COMMAND', None) == args.command:
            return plugin.main(args)
    raise AssertionError(args.command)


if __name__ == '__main__':
    sys.exit(main())
