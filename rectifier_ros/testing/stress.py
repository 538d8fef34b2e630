# Copyright 2026 The rectifier_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
``scripts/stress N``: the multi-process tests N times under load, and the pass count.

Each run is ``scripts/test`` on :data:`MULTI_PROCESS_TESTS` (extra arguments go to pytest)
while a busy loop holds one core and a disk / pip-like worker writes, fsyncs, compresses and
unpacks files (:class:`rectifier_ros.testing.load.Load`).  Every load child stops by itself
after the bound of all runs, and when this process dies; a run is bounded by ``--run-timeout``.
Prints one line per run (the output of a failed run is kept, its path printed) and
``stress: K of N runs passed``; exit status 0 only if all passed.
"""

import argparse
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import time

from .load import Load

ROOT = Path(__file__).resolve().parents[2]
#: The tests that start node processes (timing across processes).
MULTI_PROCESS_TESTS = ('test/test_faults.py', 'test/test_demo_closed_loop.py',
                       'test/test_node_gait_planner_process.py', 'test/test_load_params.py',
                       'test/test_plant_fast_gait_process.py', 'test/test_sigint_shutdown.py',
                       'test/test_fastdds_profile.py', 'test/test_one_model_process.py')


def run_once(pytest_args, timeout, log):
    """Run the tests once (output to ``log``); return (passed, s, failed ids, summary)."""
    start = time.monotonic()
    try:
        proc = subprocess.run([str(ROOT / 'scripts' / 'test'), *MULTI_PROCESS_TESTS, '-q',
                               '-p', 'no:cacheprovider', *pytest_args], cwd=ROOT,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        log.write_text(f'{exc.stdout or ""}{exc.stderr or ""}')
        return False, time.monotonic() - start, ['(run timed out)'], f'over {timeout:g} s'
    text = proc.stdout + proc.stderr
    log.write_text(text)
    failed = re.findall(r'^(?:FAILED|ERROR) (\S+)', text, flags=re.M)
    summary = [line for line in text.splitlines() if re.search(r'\d+ (passed|failed)', line)]
    return proc.returncode == 0, time.monotonic() - start, failed, (summary or [''])[-1]


def main(argv=None):
    """Entry point of ``scripts/stress``."""
    p = argparse.ArgumentParser(prog='scripts/stress', description=__doc__.split('\n\n')[1])
    p.add_argument('runs', type=int, help='number of runs')
    p.add_argument('--run-timeout', type=float, default=900.0, help='bound of one run (s)')
    p.add_argument('--no-cpu', action='store_true', help='no busy loop')
    p.add_argument('--no-disk', action='store_true', help='no disk / pip-like load')
    p.add_argument('--core', type=int, default=0, help='core the busy loop holds')
    args, pytest_args = p.parse_known_args(argv)
    if args.runs < 1:
        p.error('runs must be positive')
    passed = 0
    logs = Path(tempfile.mkdtemp(prefix='rectifier_stress_'))
    bound = args.runs * args.run_timeout + 60.0
    with Load(cpu_core=None if args.no_cpu else args.core, disk=not args.no_disk,
              seconds=bound) as load:
        for i in range(1, args.runs + 1):
            log = logs / f'run{i}.log'
            ok, seconds, failed, summary = run_once(pytest_args, args.run_timeout, log)
            passed += ok
            if ok:
                log.unlink()
            print(f'stress: run {i}/{args.runs} {"passed" if ok else "FAILED"} in '
                  f'{seconds:.0f} s ({summary.strip()}){" " + ", ".join(failed) if failed else ""}'
                  f'{"" if ok else f" (output: {log})"}'
                  f'{"" if load.alive else " [load ended early]"}', flush=True)
    print(f'stress: {passed} of {args.runs} runs passed', flush=True)
    if passed == args.runs:
        logs.rmdir()
    return 0 if passed == args.runs else 1


if __name__ == '__main__':
    sys.exit(main())
