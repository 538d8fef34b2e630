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
The local-only DDS settings: ROS traffic of tests, benchmarks and the demo stays on this host.

``LOCAL_DDS`` is the one definition the Python side uses; ``scripts/env.sh`` exports the
same values for the shell wrappers (test_skeleton.py checks that the two agree).  Fast DDS
then uses its shared-memory transport only and discovers peers on localhost only.
``RUN_DEFAULTS`` are the other variables of a test or benchmark run: the RMW, one
BLAS/OpenMP thread (two cores shared by several runs) and file-only figures.
``FASTRTPS_DEFAULT_PROFILES_FILE`` names the package's Fast DDS profile
(:data:`SERVICE_PROFILES`, config/fastdds_services.xml): a service server waits up to 2 s,
not 100 ms, for the calling client's response reader to be matched before it answers.
"""

import os
from pathlib import Path

#: Values that keep DDS on this machine; an empty ``ROS_STATIC_PEERS`` adds no remote peer.
LOCAL_DDS = {
    'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
    'ROS_STATIC_PEERS': '',
}
#: Defaults of a test or benchmark run besides the DDS transport.
RUN_DEFAULTS = {
    'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
    'OPENBLAS_NUM_THREADS': '1',
    'OMP_NUM_THREADS': '1',
    'MPLBACKEND': 'Agg',
}
#: The Fast DDS profile file of the package, relative to the source tree or the share dir.
SERVICE_PROFILES = Path('config') / 'fastdds_services.xml'
PROFILES_VARIABLE = 'FASTRTPS_DEFAULT_PROFILES_FILE'


def profiles_file():
    """
    Return the path of :data:`SERVICE_PROFILES` (str), or None if it cannot be found.

    In a checkout it is next to the package; in an install, in the package's share
    directory (found through the ament index).
    """
    source = Path(__file__).resolve().parents[2] / SERVICE_PROFILES
    if source.is_file():
        return str(source)
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('rectifier_ros')) / SERVICE_PROFILES
    except (ImportError, LookupError, ValueError):
        return None
    return str(share) if share.is_file() else None


def problems(environ=os.environ):
    """Return the reasons (empty if none) why DDS traffic could leave this machine."""
    found = [f'{name}={environ.get(name)!r} (must be {value!r})'
             for name, value in LOCAL_DDS.items() if value and environ.get(name) != value]
    if environ.get('ROS_STATIC_PEERS'):
        found.append(f'ROS_STATIC_PEERS={environ["ROS_STATIC_PEERS"]!r} (must be empty)')
    return found


def keep_local(environ=os.environ):
    """Set the :data:`LOCAL_DDS` variables that ``environ`` lacks; return ``environ``."""
    for name, value in LOCAL_DDS.items():
        environ.setdefault(name, value)
    return environ


def run_environment(environ=os.environ, pid=None):
    """
    Complete ``environ`` for a test or benchmark run; return it.

    Missing variables get the values of :data:`LOCAL_DDS` and :data:`RUN_DEFAULTS`,
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` :func:`profiles_file`, and ``ROS_DOMAIN_ID`` a
    per-run domain 1..100 derived from ``pid`` (this process's by default), as
    ``scripts/env.sh`` does.  Values already set are kept: :func:`problems` says whether
    they are local.
    """
    keep_local(environ)
    for name, value in RUN_DEFAULTS.items():
        environ.setdefault(name, value)
    profiles = profiles_file()
    if profiles is not None:
        environ.setdefault(PROFILES_VARIABLE, profiles)
    environ.setdefault('ROS_DOMAIN_ID', str((os.getpid() if pid is None else pid) % 100 + 1))
    return environ


def require_local(environ=os.environ):
    """Raise ``RuntimeError`` naming the culprits unless DDS stays on this machine."""
    found = problems(environ)
    if found:
        raise RuntimeError('refusing to run: DDS is not restricted to this machine ('
                           + '; '.join(found) + '); source scripts/env.sh')
