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
Check a colcon install of rectifier_ros the way ``ros2 run`` would use it.

Run by ``scripts/colcon_check`` with the workspace's ``install/local_setup.bash`` sourced
(``AMENT_PREFIX_PATH`` and ``PYTHONPATH`` point into the install). Checks:

* the ament index knows the package and its prefix is the install under test;
* ``lib/rectifier_ros`` holds the five executables (what ``ros2 run`` lists);
* ``share/rectifier_ros`` holds ``package.xml``, every ``config/*.yaml`` and ``*.xml``,
  ``launch/*.launch.py`` and ``rviz/*.rviz`` of the source, and the ament index marker is
  installed;
* ``rectifier_ros`` imports from the install, not from the source tree;
* each entry point's module imports from the install and has a callable ``main``
  (a module not yet in the source tree is reported as pending, not as a failure);
* ``rectifier-gait --help`` and ``python -m rectifier_ros --help`` exit 0.

Prints one line per check and a summary; exits 1 if any check failed.
"""

import argparse
import importlib
import os
import subprocess
import sys

from ament_index_python.packages import get_package_prefix
from ament_index_python.packages import PackageNotFoundError

PACKAGE = 'rectifier_ros'
EXECUTABLES = {
    'gait_planner': 'rectifier_ros.nodes.gait_planner',
    'cpg_oscillator': 'rectifier_ros.nodes.cpg_oscillator',
    'plant_sim': 'rectifier_ros.nodes.plant_sim',
    'rectifier_demo': 'rectifier_ros.nodes.demo',
    'rectifier-gait': 'rectifier_ros.cli',
}


class Checks:
    """Collects results; each is ok, pending or failed."""

    def __init__(self):
        self.failed = []
        self.pending = []
        self.passed = 0

    def check(self, ok, what, detail=''):
        """Record one check and print it."""
        if ok:
            self.passed += 1
        else:
            self.failed.append(what)
        print(f'  {"ok  " if ok else "FAIL"} {what}' + (f': {detail}' if detail else ''))
        return ok

    def pend(self, what, detail):
        """Record a check that cannot run yet (its code is not in the tree)."""
        self.pending.append(what)
        print(f'  pend {what}: {detail}')


def module_in_source(source, module):
    """Return whether ``module`` has a file (or package) in the source tree."""
    base = os.path.join(source, *module.split('.'))
    return os.path.isfile(base + '.py') or os.path.isfile(os.path.join(base, '__init__.py'))


def executables_of(prefix):
    """List the executables of the package the way ros2pkg does (files with the x bit)."""
    lib = os.path.join(prefix, 'lib', PACKAGE)
    if not os.path.isdir(lib):
        return []
    return sorted(
        name for name in os.listdir(lib)
        if os.path.isfile(os.path.join(lib, name)) and os.access(os.path.join(lib, name), os.X_OK))


def run_ok(cmd, cwd):
    """Run ``cmd``; return (exit status 0, last line of output)."""
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120)
    out = (proc.stdout + proc.stderr).strip().splitlines()
    return proc.returncode == 0, f'exit {proc.returncode}' + (f', {out[-1]}' if out else '')


def main(argv=None):
    """Run the checks; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--install-base', required=True, help='colcon install/ directory')
    parser.add_argument('--source', required=True, help='the package source (repo root)')
    args = parser.parse_args(argv)
    install = os.path.realpath(args.install_base)
    source = os.path.realpath(args.source)
    expected_prefix = os.path.join(install, PACKAGE)
    checks = Checks()

    try:
        prefix = os.path.realpath(get_package_prefix(PACKAGE))
    except PackageNotFoundError as exc:
        prefix = None
        detail = str(exc)
    else:
        detail = prefix
    checks.check(prefix == expected_prefix, 'ament index finds the package', detail)
    prefix = prefix or expected_prefix

    found = executables_of(prefix)
    missing = sorted(set(EXECUTABLES) - set(found))
    checks.check(not missing, f'lib/{PACKAGE} executables ({len(found)} found)',
                 'missing ' + ', '.join(missing) if missing else ' '.join(found))

    share = os.path.join(prefix, 'share', PACKAGE)
    marker = os.path.join(prefix, 'share', 'ament_index', 'resource_index', 'packages', PACKAGE)
    checks.check(os.path.isfile(os.path.join(share, 'package.xml')), 'share: package.xml')
    checks.check(os.path.isfile(marker), 'share: ament index marker')
    config_dir = os.path.join(source, 'config')
    configs = sorted(f for f in os.listdir(config_dir) if f.endswith(('.yaml', '.xml'))) \
        if os.path.isdir(config_dir) else []
    absent = [f for f in configs if not os.path.isfile(os.path.join(share, 'config', f))]
    if configs:
        checks.check(not absent, f'share: config/*.yaml, *.xml ({len(configs)} in source)',
                     'missing ' + ', '.join(absent) if absent else '')
    else:
        checks.pend('share: config/*.yaml', 'the source has no config/*.yaml yet')
    for sub, suffix in (('launch', '.launch.py'), ('rviz', '.rviz')):
        src = os.path.join(source, sub)
        files = sorted(f for f in os.listdir(src) if f.endswith(suffix)) \
            if os.path.isdir(src) else []
        absent = [f for f in files if not os.path.isfile(os.path.join(share, sub, f))]
        if files:
            checks.check(not absent, f'share: {sub}/*{suffix} ({len(files)} in source)',
                         'missing ' + ', '.join(absent) if absent else '')

    # Import from the install only: never from the checkout.
    sys.path[:] = [p for p in sys.path if os.path.realpath(p or os.curdir) != source]
    pkg = importlib.import_module(PACKAGE)
    where = os.path.realpath(pkg.__file__)
    checks.check(where.startswith(prefix + os.sep), f'{PACKAGE} imports from the install', where)

    for exe, module in EXECUTABLES.items():
        if not module_in_source(source, module):
            checks.pend(f'{exe}: import {module}', 'module not in the source tree yet')
            continue
        try:
            mod = importlib.import_module(module)
        except Exception as exc:  # any import failure is a failed check
            checks.check(False, f'{exe}: import {module}', f'{type(exc).__name__}: {exc}')
            continue
        checks.check(callable(getattr(mod, 'main', None)), f'{exe}: {module}.main is callable')

    if module_in_source(source, 'rectifier_ros.cli'):
        cwd = os.path.dirname(install)
        exe = os.path.join(prefix, 'lib', PACKAGE, 'rectifier-gait')
        ok, detail = run_ok([exe, '--help'], cwd)
        checks.check(ok, 'rectifier-gait --help', detail)
        ok, detail = run_ok([sys.executable, '-m', PACKAGE, '--help'], cwd)
        checks.check(ok, f'python -m {PACKAGE} --help', detail)
    else:
        checks.pend('rectifier-gait --help', 'rectifier_ros/cli.py not in the source tree yet')

    print(f'install checks: {checks.passed} passed, {len(checks.failed)} failed, '
          f'{len(checks.pending)} pending')
    return 1 if checks.failed else 0


if __name__ == '__main__':
    sys.exit(main())
