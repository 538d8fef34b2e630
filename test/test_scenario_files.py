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

"""Reading scenario files: flat parameter names, one parse per version of a file."""

import os

import pytest
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.scenarios import read_parameters

TEXT = '/**:\n  ros__parameters:\n    speed: {speed}\n    link_chain:\n      n_links: 6\n' \
       '      masses: [1.0, 2.0]\n'


def test_a_changed_file_is_read_again_and_callers_get_their_own_copy(tmp_path):
    path = tmp_path / 'scenario.yaml'
    path.write_text(TEXT.format(speed=-0.1))
    first = read_parameters(path)
    assert first == {'speed': -0.1, 'link_chain.n_links': 6, 'link_chain.masses': [1.0, 2.0]}
    first['link_chain.masses'].append(3.0)
    first['speed'] = 5.0
    assert read_parameters(path)['link_chain.masses'] == [1.0, 2.0]
    assert read_parameters(path)['speed'] == -0.1
    path.write_text(TEXT.format(speed=-0.25))
    stat = os.stat(path)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    assert read_parameters(path)['speed'] == -0.25


def test_a_file_that_is_not_a_params_file_names_itself(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('speed: 1\n')
    with pytest.raises(InvalidArgumentError, match='ros__parameters'):
        read_parameters(path)
    with pytest.raises(InvalidArgumentError, match='cannot read scenario'):
        read_parameters(tmp_path / 'missing.yaml')
