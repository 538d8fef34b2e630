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

"""docs/architecture.md lists exactly the modules of the package."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / 'docs' / 'architecture.md'
PACKAGE = ROOT / 'rectifier_ros'
ENTRY = re.compile(r'^(?P<indent> *)(?P<name>[A-Za-z_0-9]+(?:\.py|/))(?:\s|$)')


def documented_modules(text):
    """
    Return the paths named by the tree block of the page, relative to the package.

    The block starts at the line ``rectifier_ros/``; each entry is indented two spaces per
    level under its folder, a folder ends with ``/`` and a module with ``.py``.
    """
    block = text.split('```text\n', 1)[1].split('```', 1)[0].splitlines()
    assert block[0] == 'rectifier_ros/', block[0]
    stack, found = [], []
    for line in block[1:]:
        m = ENTRY.match(line)
        assert m, f'not a tree entry: {line!r}'
        depth = len(m['indent']) // 2 - 1
        assert len(m['indent']) % 2 == 0 and 0 <= depth <= len(stack), line
        del stack[depth:]
        if m['name'].endswith('/'):
            stack.append(m['name'][:-1])
        else:
            found.append('/'.join(stack + [m['name']]))
    return found


def test_the_tree_names_every_module_once_and_only_existing_ones():
    listed = documented_modules(DOC.read_text())
    actual = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob('*.py'))
    assert len(listed) == len(set(listed)), 'a module is listed twice'
    assert sorted(set(listed) - set(actual)) == [], 'listed but not in the package'
    assert sorted(set(actual) - set(listed)) == [], 'in the package but not listed'


def test_the_parser_sees_folders_and_depth():
    text = ('```text\nrectifier_ros/\n  a.py   x\n  core/\n    b.py  y\n    sub/\n'
            '      c.py\n  d.py\n```\n')
    assert documented_modules(text) == ['a.py', 'core/b.py', 'core/sub/c.py', 'd.py']
