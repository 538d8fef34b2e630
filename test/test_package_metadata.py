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
package.xml, setup.py and setup.cfg agree with each other and with the design.

ament_xmllint (not on PyPI) validates package.xml against the format-3 schema; this test
checks what matters to colcon, rosdep and ``ros2 run`` instead: the format, the identity of
the package, its dependencies, its build type, the files it installs and its executables.
"""

import configparser
import glob
import importlib
import importlib.metadata
import importlib.util
import os
import runpy
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
import setuptools

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = 'rectifier_ros'

#: Executables of the design (design.md): name -> entry point.
EXECUTABLES = {
    'gait_planner': 'rectifier_ros.nodes.gait_planner:main',
    'cpg_oscillator': 'rectifier_ros.nodes.cpg_oscillator:main',
    'plant_sim': 'rectifier_ros.nodes.plant_sim:main',
    'rectifier_demo': 'rectifier_ros.nodes.demo:main',
    'rectifier-gait': 'rectifier_ros.cli:main',
}
#: Runtime dependencies: ROS packages (import name = package name) and rosdep keys -> module.
ROS_EXEC_DEPENDS = (
    'rclpy', 'std_msgs', 'std_srvs', 'sensor_msgs', 'trajectory_msgs', 'nav_msgs',
    'geometry_msgs', 'diagnostic_msgs', 'rosgraph_msgs', 'builtin_interfaces', 'rcl_interfaces')
ROSDEP_MODULES = {
    'python3-numpy': 'numpy', 'python3-scipy': 'scipy',
    'python3-matplotlib': 'matplotlib', 'python3-pil': 'PIL', 'python3-yaml': 'yaml'}
TEST_DEPENDS = ('ament_flake8', 'ament_pep257', 'python3-pytest')
# Declared for a ROS install (rosdep installs them there) but without a wheel on the package
# index this venv is built from; the node that uses one must work without it and say so.
NOT_ON_INDEX = {
    'tf2_msgs': 'plant_sim publishes /tf where tf2_msgs is installed and reports '
                '"tf: unavailable" in its diagnostics otherwise',
}


@pytest.fixture(scope='module')
def manifest():
    return ET.parse(os.path.join(ROOT, 'package.xml')).getroot()


@pytest.fixture(scope='module')
def setup_kwargs():
    """Run setup.py with setuptools.setup replaced by a recorder; return its arguments."""
    recorded = {}
    real_setup = setuptools.setup
    cwd = os.getcwd()
    setuptools.setup = recorded.update
    try:
        os.chdir(ROOT)  # setup.py globs config/*.yaml relative to its directory
        runpy.run_path(os.path.join(ROOT, 'setup.py'), run_name='__main__')
    finally:
        setuptools.setup = real_setup
        os.chdir(cwd)
    assert recorded, 'setup.py did not call setuptools.setup'
    return recorded


def texts(manifest, tag):
    return [e.text.strip() for e in manifest.findall(tag)]


def test_manifest_identity(manifest, setup_kwargs):
    assert manifest.tag == 'package'
    assert manifest.get('format') == '3'
    assert texts(manifest, 'name') == [PACKAGE] == [setup_kwargs['name']]
    assert texts(manifest, 'version') == [setup_kwargs['version']]
    assert texts(manifest, 'license') == ['Apache-2.0'] == [setup_kwargs['license']]
    assert texts(manifest, 'description')[0], 'empty <description>'
    maintainers = manifest.findall('maintainer')
    assert maintainers and all(m.get('email') and m.text.strip() for m in maintainers)
    assert [e.text for e in manifest.findall('export/build_type')] == ['ament_python']


def declared(tag):
    root = ET.parse(os.path.join(ROOT, 'package.xml')).getroot()
    return [e.text.strip() for e in root.findall(tag)]


def test_manifest_dependencies():
    exec_depends = declared('exec_depend')
    assert set(ROS_EXEC_DEPENDS) | set(ROSDEP_MODULES) <= set(exec_depends)
    assert len(set(exec_depends)) == len(exec_depends), 'duplicate <exec_depend>'
    assert set(TEST_DEPENDS) <= set(declared('test_depend'))
    assert not declared('build_depend'), 'an ament_python package needs no <build_depend>'


@pytest.mark.parametrize('key', declared('exec_depend'))
def test_exec_depend_is_installed(key):
    # requirements.txt must provide every runtime dependency that package.xml declares:
    # a ROS package imports under its own name, a rosdep key through ROSDEP_MODULES.
    if key.startswith('python3-'):
        assert key in ROSDEP_MODULES, f'add the module of rosdep key {key} to ROSDEP_MODULES'
    module = ROSDEP_MODULES.get(key, key)
    if key in NOT_ON_INDEX and importlib.util.find_spec(module) is None:
        pytest.skip(f'{key} has no wheel on the package index: {NOT_ON_INDEX[key]}')
    assert importlib.util.find_spec(module) is not None, f'{module} ({key}) is not importable'


def test_packages_not_on_the_index_are_declared():
    assert set(NOT_ON_INDEX) <= set(declared('exec_depend'))


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    cfg = configparser.ConfigParser()
    assert cfg.read(os.path.join(ROOT, 'setup.cfg'))
    assert cfg.get('develop', 'script_dir') == '$base/lib/' + PACKAGE
    assert cfg.get('install', 'install_scripts') == '$base/lib/' + PACKAGE


def test_setup_packages_and_requirements(setup_kwargs):
    packages = setup_kwargs['packages']
    for sub in ('', '.core', '.models', '.nodes'):
        assert PACKAGE + sub in packages
    assert not [p for p in packages if p == 'test' or p.startswith('test.')]
    assert setup_kwargs['install_requires'] == ['setuptools']
    assert 'pytest' in setup_kwargs['extras_require']['test']
    assert setup_kwargs['zip_safe'] is True


def test_setup_data_files(setup_kwargs):
    data_files = {dest: sorted(files) for dest, files in setup_kwargs['data_files']}
    marker = 'resource/' + PACKAGE
    assert data_files['share/ament_index/resource_index/packages'] == [marker]
    assert os.path.isfile(os.path.join(ROOT, marker))
    assert 'package.xml' in data_files['share/' + PACKAGE]
    configs = sorted(
        os.path.relpath(p, ROOT) for pattern in ('*.yaml', '*.xml')
        for p in glob.glob(os.path.join(ROOT, 'config', pattern)))
    assert data_files[os.path.join('share', PACKAGE, 'config')] == configs


def test_setup_console_scripts_match_design(setup_kwargs):
    scripts = setup_kwargs['entry_points']['console_scripts']
    parsed = dict(s.replace(' ', '').split('=', 1) for s in scripts)
    assert len(parsed) == len(scripts), 'duplicate console script'
    assert parsed == EXECUTABLES


def test_installed_console_scripts_are_current():
    # The venv (pip install -e .) or colcon install must expose the same entry points.
    try:
        dist = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        pytest.skip(f'{PACKAGE} is not installed (run scripts/setup)')
    installed = {ep.name: ep.value for ep in dist.entry_points if ep.group == 'console_scripts'}
    assert installed == EXECUTABLES, 'installed entry points are stale: rerun scripts/setup'


def module_in_tree(module):
    base = os.path.join(ROOT, *module.split('.'))
    return os.path.isfile(base + '.py') or os.path.isfile(os.path.join(base, '__init__.py'))


@pytest.mark.parametrize('name', sorted(EXECUTABLES))
def test_entry_point_resolves(name):
    module, func = EXECUTABLES[name].split(':')
    if not module_in_tree(module):
        pytest.skip(f'{module} is not in the tree yet')
    assert callable(getattr(importlib.import_module(module), func))


def test_python_m_runs_the_cli():
    if not module_in_tree('rectifier_ros.cli'):
        pytest.skip('rectifier_ros.cli is not in the tree yet')
    proc = subprocess.run([sys.executable, '-m', PACKAGE, '--help'], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert 'plan' in proc.stdout, proc.stdout
