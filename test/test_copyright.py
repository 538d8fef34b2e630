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
Every Python file of the package starts with the Apache-2.0 header of tools/.

ament_copyright is not on PyPI, so this test does its job for our one license: the file must
begin with ``tools/LICENSE_HEADER.txt`` verbatim (after an optional ``#!`` line).
"""

import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKIP_DIRS = {'build', 'install', 'log', 'out'}


def python_files():
    """Return the repo's .py files: tracked plus untracked-but-not-ignored (or a walk)."""
    try:
        out = subprocess.run(
            ['git', 'ls-files', '--cached', '--others', '--exclude-standard', '-z', '--', '*.py'],
            cwd=ROOT, capture_output=True, check=True, timeout=60).stdout
        files = [f for f in out.decode().split('\0') if f]
        return sorted(f for f in files if os.path.isfile(os.path.join(ROOT, f)))
    except (OSError, subprocess.CalledProcessError):
        pass  # not a git checkout (e.g. a source tarball): walk instead
    found = []
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if d not in SKIP_DIRS and d[0] not in '._']
        found += [os.path.relpath(os.path.join(dirpath, f), ROOT)
                  for f in filenames if f.endswith('.py')]
    return sorted(found)


def has_header(text, header):
    """Return whether ``text`` starts with ``header``, after an optional shebang line."""
    if text.startswith('#!'):
        text = text.partition('\n')[2]
    return text.startswith(header)


def test_has_header_rejects_altered_headers():
    header = '# Copyright 2026 X\n#\n# Licensed under the Apache License, Version 2.0\n'
    assert has_header(header + '\nimport os\n', header)
    assert has_header('#!/usr/bin/env python3\n' + header, header)
    assert not has_header('\n' + header, header)
    assert not has_header(header.replace('2026', '2025'), header)
    assert not has_header('"""Docstring first."""\n' + header, header)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    with open(os.path.join(ROOT, 'tools', 'LICENSE_HEADER.txt'), encoding='utf-8') as f:
        header = f.read()
    files = python_files()
    assert 'setup.py' in files and 'test/test_copyright.py' in files, files
    missing = []
    for name in files:
        with open(os.path.join(ROOT, name), encoding='utf-8') as f:
            if not has_header(f.read(len(header) + 200), header):
                missing.append(name)
    assert not missing, \
        'Files without the license header of tools/LICENSE_HEADER.txt:\n' + '\n'.join(missing)
