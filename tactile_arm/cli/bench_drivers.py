"""tactile-arm bench second-driver: how fast a second arm_driver on the domain stops.

An arm_driver runs for ``--after`` s; then a second one is started (the installed executable,
as ``ros2 run`` starts it, with the default start check), ``--runs`` times. The figures, each
run: which check stopped the second one (the start gate's graph check, or the claim of the
driver that runs: sim/driver_claim.py), its exit code, the wall time from its start to its exit,
and from its node's first log line to the line that stops it (both from the system clock).
"""

import json
import re
import signal
import subprocess
import sys
import tempfile
import time
from typing import Dict, Optional

STAMP = re.compile(r'\[(\d+\.\d+)\]')


def register_bench(bsub) -> None:
    p = bsub.add_parser('second-driver', help='how fast a second arm_driver on a domain stops',
                        description=__doc__.split('\n\n')[1])
    p.add_argument('--runs', type=int, default=3, help='second drivers to start (default 3)')
    p.add_argument('--after', type=float, default=10.0,
                   help='s the first driver runs before each second one (default 10)')
    p.add_argument('--json', default='', help='write the figures to FILE')
    p.set_defaults(bench_main=bench_second_driver)


def _log_time(line: str) -> Optional[float]:
    match = STAMP.search(line)
    return float(match.group(1)) if match else None


def _wait_for(proc: subprocess.Popen, log_path: str, text: str, timeout: float) -> bool:
    """Whether ``text`` appears in the log file ``proc`` writes within ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        with open(log_path, errors='replace') as fh:
            if text in fh.read():
                return True
        time.sleep(0.05)
    return False


def second_driver_run(exe: str) -> Dict[str, object]:
    """Start a second driver beside the running one; what stopped it and how fast."""
    t0 = time.time()
    proc = subprocess.Popen([exe], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=120.0)
    except subprocess.TimeoutExpired:
        from tactile_arm.processes import stop_process_group
        stop_process_group(proc, signal.SIGINT, 10.0)
        out = proc.stdout.read() if proc.stdout else ''
    t1 = time.time()
    lines = out.splitlines()
    fatal = next((ln for ln in lines if 'cannot start' in ln or 'cannot run on' in ln), '')
    first = next((_log_time(ln) for ln in lines if _log_time(ln) is not None), None)
    by = ('graph check' if 'already has a publisher' in fatal else
          'claim' if 'another arm driver' in fatal else 'none')
    ran = any('the world runs' in ln for ln in lines)
    fatal_t = _log_time(fatal) if fatal else None
    return {'exit_code': proc.returncode, 'stopped_by': by, 'ran_before_stop': ran,
            'start_to_exit_s': round(t1 - t0, 3),
            'node_up_to_stop_s': (round(fatal_t - first, 3)
                                  if fatal_t is not None and first is not None else None),
            'line': fatal.strip()}


def bench_second_driver(args) -> int:
    from tactile_arm.cli.run import executable_path
    from tactile_arm.processes import stop_process_group
    if args.runs < 1 or not args.after >= 0.0:
        print('tactile-arm bench second-driver: --runs >= 1, --after >= 0', file=sys.stderr)
        return 2
    exe = str(executable_path('arm_driver'))
    log = tempfile.NamedTemporaryFile('w+', prefix='first_driver_', suffix='.log')
    first = subprocess.Popen([exe], stdout=log, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True)
    rows = []
    try:
        if not _wait_for(first, log.name, 'the world runs', 60.0):
            with open(log.name, errors='replace') as fh:
                print('the first driver did not start:\n' + fh.read()[-3000:], file=sys.stderr)
            return 1
        for k in range(args.runs):
            time.sleep(args.after)
            row = second_driver_run(exe)
            rows.append(row)
            took = row['node_up_to_stop_s']
            print(f'second driver {k + 1}/{args.runs}: exit {row["exit_code"]}, stopped by the '
                  f'{row["stopped_by"]}{" after it ran" if row["ran_before_stop"] else ""}, '
                  f'{row["start_to_exit_s"]:.2f} s from its start to its exit'
                  + (f', {took:.3f} s from its node up to the stop' if took is not None
                     else ''), flush=True)
        alive = first.poll() is None
    finally:
        stop_process_group(first, signal.SIGINT, 10.0)
        log.close()
    ok = all(r['exit_code'] == 2 for r in rows) and alive
    print(f'\nevery second driver exited 2 and the first ran on: {ok}')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump({'after_s': args.after, 'runs': rows, 'first_ran_on': alive}, fh,
                      indent=2)
    return 0 if ok else 1
