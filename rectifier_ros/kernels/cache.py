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
Where compiled C kernels are kept: only in a directory, and from files, no one else can write.

A process loads (executes) the shared libraries it finds in the cache, and
their names are predictable (a hash of public inputs), so the cache must be
private.  :func:`cache_dir` returns the first candidate that it can create
(mode 0700) and that, checked with ``os.lstat`` (a symbolic link is refused,
not followed),

* is a directory owned by the current user and not writable by group or others,
* has a parent that no other user can replace it in (owned by the user or
  root, and either not writable by group or others or sticky, as ``/tmp`` is).

Candidates, in order: ``$RECTIFIER_KERNEL_CACHE``, else
``$XDG_CACHE_HOME/rectifier_ros`` (``~/.cache/rectifier_ros``); then
``<tmp>/rectifier_ros-<uid>``; then a private directory made by
:func:`tempfile.mkdtemp` for this process (removed at exit).  When none is
usable the C backend is unavailable (:class:`~.errors.KernelUnavailable`) and
the plants use numba or numpy.  A library is loaded only if
:func:`untrusted_file` finds nothing wrong with it (a regular file, owned by
the user, not writable by group or others); otherwise it is rebuilt under a
temporary name and moved over the old one atomically (:mod:`.cbuild`).
Every refusal is logged once (logger ``rectifier_ros.kernels.cache``,
warning) with the directory or file and the reason.
"""

import atexit
import logging
import os
import shutil
import stat
import tempfile

from .errors import KernelUnavailable

_LOG = logging.getLogger(__name__)
_REPORTED = set()
_PRIVATE = []


def report_once(message):
    """Log ``message`` as a warning the first time it is given in this process."""
    if message not in _REPORTED:
        _REPORTED.add(message)
        _LOG.warning('%s', message)


def candidates():
    """Return the shared cache directories to try, in order (see the module docstring)."""
    base = os.environ.get('RECTIFIER_KERNEL_CACHE')
    if not base:
        xdg = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
        base = os.path.join(xdg, 'rectifier_ros')
    return [base, os.path.join(tempfile.gettempdir(), f'rectifier_ros-{os.getuid()}')]


def _writable_by_others(mode):
    return mode & (stat.S_IWGRP | stat.S_IWOTH)


def _owner_problem(st):
    """Return why ``st`` (an lstat result) is not owned and writable by this user only."""
    uid = os.getuid()
    if st.st_uid != uid:
        return f'it is owned by uid {st.st_uid}, not by this user (uid {uid})'
    if _writable_by_others(st.st_mode):
        return f'it is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})'
    return None


def _lstat_problem(path, is_kind, kind):
    """Return why ``path`` (not followed if a link) is not a ``kind`` only we can write."""
    try:
        st = os.lstat(path)
    except OSError as exc:
        return f'cannot stat it ({exc.strerror})'
    if stat.S_ISLNK(st.st_mode):
        return 'it is a symbolic link'
    if not is_kind(st.st_mode):
        return f'it is not a {kind}'
    return _owner_problem(st)


def untrusted_directory(path):
    """Return why ``path`` is not a private directory for kernels, or None when it is."""
    problem = _lstat_problem(path, stat.S_ISDIR, 'directory')
    if problem:
        return problem
    parent = os.path.dirname(os.path.abspath(path))
    try:
        pst = os.stat(parent)
    except OSError as exc:
        return f'cannot stat its parent {parent} ({exc.strerror})'
    if pst.st_uid not in (os.getuid(), 0) or (
            _writable_by_others(pst.st_mode) and not pst.st_mode & stat.S_ISVTX):
        return (f'its parent {parent} lets another user replace it (owner uid {pst.st_uid}, '
                f'mode {stat.S_IMODE(pst.st_mode):04o})')
    if not os.access(path, os.W_OK | os.X_OK):
        return 'it is not writable'
    return None


def untrusted_file(path):
    """Return why the library ``path`` must not be loaded, or None when it may be."""
    return _lstat_problem(path, stat.S_ISREG, 'regular file')


def _private_dir():
    """Return this process's own directory from :func:`tempfile.mkdtemp` (made once)."""
    if not _PRIVATE:
        path = tempfile.mkdtemp(prefix='rectifier_ros-kernels-')
        atexit.register(shutil.rmtree, path, True)
        _PRIVATE.append(path)
    return _PRIVATE[0]


def cache_dir():
    """
    Return a private directory for compiled kernels (see the module docstring).

    Raises :class:`~.errors.KernelUnavailable` when even a fresh
    :func:`tempfile.mkdtemp` directory is not private.
    """
    refused = []
    for path in candidates():
        try:
            os.makedirs(path, mode=0o700, exist_ok=True)
        except OSError as exc:
            refused.append(f'{path} ({exc.strerror or exc})')
            continue
        problem = untrusted_directory(path)
        if problem is None:
            if refused:
                report_once(f'compiled kernels are kept in {path}; refused: ' + '; '.join(refused))
            return path
        refused.append(f'{path} ({problem})')
    try:
        path = _private_dir()
        problem = untrusted_directory(path)
    except OSError as exc:
        path, problem = 'a new temporary directory', f'cannot make it ({exc.strerror or exc})'
    if problem is not None:
        raise KernelUnavailable('no private directory for compiled kernels; refused: '
                                + '; '.join(refused + [f'{path} ({problem})']))
    report_once(f'compiled kernels are kept in {path}, private to this process (removed '
                'at exit); refused: ' + '; '.join(refused))
    return path
