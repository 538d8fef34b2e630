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
The compiled-kernel cache is private: planted directories and libraries are refused.

Each case plants what another local user could: the shared fallback
``<tmp>/rectifier_ros-<uid>`` made world-writable, owned by someone else
(uid 65534, ``nobody``; the tests run as root, which could write into it
anyway), or a symbolic link; a cache directory whose parent anyone can
rename entries in; and, inside a private cache, a library with the expected
name that is owned by another user or writable by others and that answers
differently from the real one.  A fresh process then builds and loads a
probe library: it must answer from the real source, never use the planted
directory, and say once in the log what it refused and why.  The user cache
is made unavailable by pointing ``XDG_CACHE_HOME`` below a regular file
(``makedirs`` fails there even for root).
"""

import json
import logging
import os
import shutil
import stat
import subprocess
import sys

import pytest
from rectifier_ros.kernels import cache, cbuild

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SOURCE = 'int answer(void) { return 42; }\n'
PLANTED = 'int answer(void) { return 666; }\n'
NOBODY = 65534
as_root = pytest.mark.skipif(os.geteuid() != 0, reason='needs root to chown to another uid')
has_cc = pytest.mark.skipif(cbuild.compiler() is None, reason='no C compiler')

PROBE = (
    'import json, logging, sys\n'
    'logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")\n'
    'from rectifier_ros.kernels import cbuild\n'
    'lib = cbuild.load("probe", sys.argv[1])\n'
    'print(json.dumps({"answer": lib.answer(), "path": lib._name}))\n')


def probe(tmp_path, user_cache=None):
    """Load the probe library in a fresh process; return (answer, library path, log lines)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get('PYTHONPATH', '')]),
               TMPDIR=str(tmp_path / 'tmp'), XDG_CACHE_HOME=str(tmp_path / 'file' / 'cache'))
    env.pop('RECTIFIER_KERNEL_CACHE', None)
    if user_cache is not None:
        env['RECTIFIER_KERNEL_CACHE'] = str(user_cache)
    proc = subprocess.run([sys.executable, '-c', PROBE, SOURCE], env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    log = [line for line in proc.stderr.splitlines() if line.startswith(cache.__name__)]
    return out['answer'], out['path'], log


@pytest.fixture
def machine(tmp_path, monkeypatch):
    """Give this process and :func:`probe` a temp dir of their own and no user cache."""
    (tmp_path / 'tmp').mkdir(mode=0o755)
    (tmp_path / 'file').write_text('not a directory')
    monkeypatch.setattr('tempfile.tempdir', str(tmp_path / 'tmp'))
    monkeypatch.delenv('RECTIFIER_KERNEL_CACHE', raising=False)
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'file' / 'cache'))
    monkeypatch.setattr(cache, '_REPORTED', set())
    monkeypatch.setattr(cache, '_PRIVATE', [])
    return tmp_path


def shared_fallback(tmp_path):
    return tmp_path / 'tmp' / f'rectifier_ros-{os.getuid()}'


def plant_world_writable(path):
    path.mkdir()
    path.chmod(0o777)
    return 'writable by group or others (mode 0777)'


def plant_foreign(path):
    path.mkdir(mode=0o700)
    os.chown(path, NOBODY, NOBODY)
    return f'owned by uid {NOBODY}'


def plant_symlink(path):
    target = path.parent.parent / 'elsewhere'
    target.mkdir(mode=0o700)
    path.symlink_to(target)
    return 'symbolic link'


PLANTS = [pytest.param(plant_world_writable, id='world-writable'),
          pytest.param(plant_foreign, id='foreign-owner', marks=as_root),
          pytest.param(plant_symlink, id='symlink')]


@pytest.mark.parametrize('plant', PLANTS)
def test_a_planted_fallback_directory_is_refused_once_with_the_reason(machine, plant, caplog):
    planted = shared_fallback(machine)
    reason = plant(planted)
    with caplog.at_level(logging.WARNING, logger=cache.__name__):
        first = cache.cache_dir()
        second = cache.cache_dir()
    assert first == second
    assert os.path.dirname(first) == str(machine / 'tmp') and first != str(planted)
    st = os.lstat(first)
    assert stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid()
    assert stat.S_IMODE(st.st_mode) == 0o700
    warnings = [r.getMessage() for r in caplog.records if r.name == cache.__name__]
    assert len(warnings) == 1, warnings
    assert first in warnings[0] and str(planted) in warnings[0] and reason in warnings[0]


@has_cc
@pytest.mark.parametrize('plant', PLANTS)
def test_no_library_is_built_into_or_loaded_from_a_planted_directory(machine, plant):
    planted = shared_fallback(machine)
    reason = plant(planted)
    contents = sorted(os.listdir(planted))
    answer, path, log = probe(machine)
    assert answer == 42
    assert not path.startswith(str(planted) + os.sep)
    assert os.path.basename(os.path.dirname(path)).startswith('rectifier_ros-kernels-')
    assert not os.path.exists(os.path.dirname(path))        # private: removed at exit
    assert sorted(os.listdir(planted)) == contents
    assert len(log) == 1 and reason in log[0], log


@has_cc
def test_a_private_fallback_directory_is_used_and_made_0700(machine):
    answer, path, log = probe(machine)
    assert answer == 42 and log == [
        f'{cache.__name__}: compiled kernels are kept in {shared_fallback(machine)}; refused: '
        f'{machine / "file" / "cache" / "rectifier_ros"} (Not a directory)']
    assert os.path.dirname(path) == str(shared_fallback(machine))
    assert stat.S_IMODE(os.lstat(shared_fallback(machine)).st_mode) == 0o700


def test_a_cache_in_a_directory_others_can_write_is_refused_unless_sticky(machine, monkeypatch):
    shared = machine / 'shared'
    shared.mkdir()
    shared.chmod(0o777)
    user_cache = shared / 'cache'
    user_cache.mkdir(mode=0o700)
    monkeypatch.setenv('RECTIFIER_KERNEL_CACHE', str(user_cache))
    assert 'lets another user replace it' in cache.untrusted_directory(str(user_cache))
    assert cache.cache_dir() == str(shared_fallback(machine))
    shared.chmod(0o1777)                                       # sticky, as /tmp is
    assert cache.untrusted_directory(str(user_cache)) is None
    assert cache.cache_dir() == str(user_cache)


def plant_library(path, mode, owner):
    """Compile :data:`PLANTED` to ``path`` with ``mode`` and ``owner``."""
    src = path.with_suffix('.c')
    src.write_text(PLANTED)
    subprocess.run([*cbuild.compiler(), *cbuild.CFLAGS, '-o', str(path), str(src)], check=True)
    src.unlink()
    os.chown(path, owner, owner)
    path.chmod(mode)


@has_cc
@pytest.mark.parametrize('mode, owner, reason', [
    pytest.param(0o755, NOBODY, f'owned by uid {NOBODY}', id='foreign-owner', marks=as_root),
    pytest.param(0o777, os.getuid(), 'writable by group or others (mode 0777)',
                 id='world-writable')])
def test_a_planted_library_in_the_cache_is_rebuilt_not_loaded(machine, mode, owner, reason):
    user_cache = machine / 'cache'
    answer, path, log = probe(machine, user_cache)          # the real one, to learn its name
    assert answer == 42 and os.path.dirname(path) == str(user_cache) and log == []
    os.remove(path)
    plant_library(machine / 'planted.so', mode, owner)
    shutil.move(machine / 'planted.so', path)
    answer, again, log = probe(machine, user_cache)
    assert answer == 42 and again == path
    assert len(log) == 1 and f'rebuilding {path}' in log[0] and reason in log[0], log
    st = os.lstat(path)
    assert st.st_uid == os.getuid() and not st.st_mode & 0o022
    answer, _, log = probe(machine, user_cache)              # now trusted: loaded silently
    assert answer == 42 and log == []


@has_cc
def test_a_symlinked_library_is_replaced_not_followed(machine):
    user_cache = machine / 'cache'
    _, path, _ = probe(machine, user_cache)
    os.remove(path)
    plant_library(machine / 'planted.so', 0o755, os.getuid())
    os.symlink(machine / 'planted.so', path)
    answer, _, log = probe(machine, user_cache)
    assert answer == 42 and 'symbolic link' in log[0]
    assert not os.path.islink(path) and (machine / 'planted.so').exists()


NO_C = (
    'from rectifier_ros.core.plant import BilinearPlant\n'
    'from rectifier_ros.scenarios import load_scenario\n'
    'plant = BilinearPlant(load_scenario("leech", {"n_links": 4}).bundle.bilinear)\n'
    'print(plant.torque_kernel("c"), plant.kernel_problems)\n')


@has_cc
def test_without_any_private_directory_the_c_backend_is_unavailable(machine):
    # <tmp> itself is world-writable and not sticky: neither <tmp>/rectifier_ros-<uid> nor
    # a mkdtemp directory in it can be kept from other users; the plant integrates in numpy.
    (machine / 'tmp').chmod(0o777)
    with pytest.raises(cbuild.KernelUnavailable, match='no private directory') as info:
        cache.cache_dir()
    assert str(info.value).count('lets another user replace it') == 2
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get('PYTHONPATH', '')]),
               TMPDIR=str(machine / 'tmp'), XDG_CACHE_HOME=str(machine / 'file' / 'cache'))
    env.pop('RECTIFIER_KERNEL_CACHE', None)
    before = sorted(os.listdir(machine / 'tmp'))
    proc = subprocess.run([sys.executable, '-c', NO_C], env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("None ['c: no private directory for compiled kernels")
    assert sorted(os.listdir(machine / 'tmp')) == before     # its mkdtemp directory is removed
