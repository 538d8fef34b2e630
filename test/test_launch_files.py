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
launch/*.launch.py: valid Python that names only executables and files the package installs.

The launch package is not on PyPI, so the main checks read the files' syntax tree: every
``Node(package='rectifier_ros', executable=...)`` names a console script of setup.py, every
file reached through ``FindPackageShare`` is installed by setup.py's data_files, every
``LaunchConfiguration`` is declared with ``DeclareLaunchArgument`` in the file (or passed on
to the included file), and the arguments the issue asks for are there with their choices.
Where ``launch`` and ``launch_ros`` are importable, the descriptions are also built and
visited with a ``LaunchContext`` (nothing is started).
"""

import ast
import os
import runpy

import pytest
import setuptools

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = 'rectifier_ros'
LAUNCH_DIR = os.path.join(ROOT, 'launch')
FILES = ('demo.launch.py', 'nodes.launch.py')


@pytest.fixture(scope='module')
def setup_kwargs():
    """Run setup.py with setuptools.setup replaced by a recorder; return its arguments."""
    recorded = {}
    real_setup, cwd = setuptools.setup, os.getcwd()
    setuptools.setup = recorded.update
    try:
        os.chdir(ROOT)
        runpy.run_path(os.path.join(ROOT, 'setup.py'), run_name='__main__')
    finally:
        setuptools.setup = real_setup
        os.chdir(cwd)
    return recorded


def installed_share_files(setup_kwargs):
    """Paths relative to share/rectifier_ros of every file setup.py installs there."""
    share = os.path.join('share', PACKAGE)
    out = set()
    for dest, files in setup_kwargs['data_files']:
        if dest == share or dest.startswith(share + os.sep):
            rel = os.path.relpath(dest, share)
            for f in files:
                out.add(os.path.normpath(os.path.join(rel, os.path.basename(f))))
    return out


def parse(name):
    with open(os.path.join(LAUNCH_DIR, name)) as f:
        return ast.parse(f.read(), filename=name)


def calls(tree, func_name):
    """Every call of a function or class named ``func_name`` in the tree."""
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and (
        getattr(n.func, 'id', None) == func_name or getattr(n.func, 'attr', None) == func_name)]


def keyword(call, name):
    for kw in call.keywords:
        if kw.arg == name:
            return kw.value
    return None


def constant(node):
    assert isinstance(node, ast.Constant), ast.dump(node)
    return node.value


def declared_arguments(tree):
    """Name -> (default, choices) of every DeclareLaunchArgument."""
    out = {}
    for call in calls(tree, 'DeclareLaunchArgument'):
        name = constant(call.args[0])
        default = keyword(call, 'default_value')
        choices = keyword(call, 'choices')
        out[name] = (None if default is None else constant(default),
                     None if choices is None else [constant(e) for e in choices.elts])
    return out


def share_paths(tree):
    """Return the path pieces after FindPackageShare(PACKAGE) of each PathJoinSubstitution."""
    share_names = {t.id for n in ast.walk(tree) if isinstance(n, ast.Assign)
                   and isinstance(n.value, ast.Call) and calls(n.value, 'FindPackageShare')
                   for t in n.targets}
    paths = []
    for call in calls(tree, 'PathJoinSubstitution'):
        head, *rest = call.args[0].elts
        if isinstance(head, ast.Name) and head.id in share_names:
            paths.append(rest)
        elif isinstance(head, ast.Call) and calls(head, 'FindPackageShare'):
            assert getattr(head.args[0], 'id', None) == 'PACKAGE'
            paths.append(rest)
    return paths


@pytest.mark.parametrize('name', FILES)
def test_launch_file_is_valid_python_with_a_description_function(name):
    tree = parse(name)
    compile(tree, name, 'exec')
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert 'generate_launch_description' in functions
    package = [n.value.value for n in tree.body if isinstance(n, ast.Assign)
               and [t.id for t in n.targets] == ['PACKAGE']]
    assert package == [PACKAGE]


def test_nodes_name_installed_executables(setup_kwargs):
    scripts = {s.split('=')[0].strip()
               for s in setup_kwargs['entry_points']['console_scripts']}
    tree = parse('nodes.launch.py')
    nodes = calls(tree, 'Node')
    ours = []
    for node in nodes:
        package = keyword(node, 'package')
        executable = constant(keyword(node, 'executable'))
        if isinstance(package, ast.Name):  # PACKAGE
            assert package.id == 'PACKAGE'
            ours.append(executable)
        else:
            assert constant(package) == 'rviz2' and executable == 'rviz2'
    assert set(ours) == {'gait_planner', 'cpg_oscillator', 'plant_sim'}
    assert set(ours) <= scripts


def test_files_found_in_share_are_installed(setup_kwargs):
    installed = installed_share_files(setup_kwargs)
    assert {'launch/demo.launch.py', 'launch/nodes.launch.py', 'rviz/rectifier.rviz'} <= installed
    # demo.launch.py: config/<scenario>.yaml for the default scenario and every shipped one.
    demo = parse('demo.launch.py')
    pieces = share_paths(demo)
    assert ['launch', 'nodes.launch.py'] in [[constant(p) for p in parts] for parts in pieces
                                             if all(isinstance(p, ast.Constant) for p in parts)]
    configs = [parts for parts in pieces if constant(parts[0]) == 'config']
    assert len(configs) == 1
    default_scenario = declared_arguments(demo)['scenario'][0]
    assert f'config/{default_scenario}.yaml' in installed
    shipped = sorted(f for f in installed if f.startswith('config/'))
    assert len(shipped) == len(os.listdir(os.path.join(ROOT, 'config')))
    nodes = parse('nodes.launch.py')
    assert [[constant(p) for p in parts] for parts in share_paths(nodes)] == [
        ['rviz', 'rectifier.rviz']]


@pytest.mark.parametrize('name', FILES)
def test_every_launch_configuration_is_declared(name):
    tree = parse(name)
    declared = declared_arguments(tree)
    used = {constant(c.args[0]) for c in calls(tree, 'LaunchConfiguration')}
    assert used <= set(declared), used - set(declared)


def test_arguments_of_the_issue_with_their_choices():
    demo = declared_arguments(parse('demo.launch.py'))
    nodes = declared_arguments(parse('nodes.launch.py'))
    for args in (demo, nodes):
        assert args['objective'][0] == ''
        assert args['dynamics'] == ('nonlinear', ['nonlinear', 'bilinear'])
        assert args['use_sim_time'] == ('false', ['true', 'false'])
        assert args['rviz'] == ('false', ['true', 'false'])
    assert demo['scenario'][0] == 'leech'
    assert nodes['params_file'][0] is None  # required
    # demo passes every argument nodes.launch.py declares.
    include = calls(parse('demo.launch.py'), 'IncludeLaunchDescription')[0]
    passed = keyword(include, 'launch_arguments').func.value.keys
    assert {constant(k) for k in passed} == set(nodes)


def test_objectives_named_in_the_docstrings_exist():
    from rectifier_ros.core.objectives import OBJECTIVES
    for name in FILES:
        doc = ast.get_docstring(parse(name))
        for word in doc.replace('\\', ' ').split():
            if word.startswith('objective:='):
                assert word.split(':=')[1] in OBJECTIVES


# -- with the launch package ---------------------------------------------------------------


def _launch_modules():
    launch = pytest.importorskip('launch')
    if not hasattr(launch, 'LaunchService'):  # only this checkout's launch/ directory
        pytest.skip('the launch package is not installed')
    pytest.importorskip('launch_ros')
    return launch


def visit(launch, description, arguments):
    """Visit a description recursively, as LaunchService does, without executing processes."""
    from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
    from launch_ros.actions import Node
    context = launch.LaunchContext()
    for key, value in arguments.items():
        context.launch_configurations[key] = value
    nodes = []

    def walk(entities):
        for entity in entities:
            if isinstance(entity, Node):
                if entity.condition is None or entity.condition.evaluate(context):
                    entity._perform_substitutions(context)
                    nodes.append(entity)
                continue
            if isinstance(entity, DeclareLaunchArgument):
                entity.visit(context)
                continue
            if isinstance(entity, IncludeLaunchDescription):
                for key, value in entity.launch_arguments:
                    context.launch_configurations[key] = launch.utilities.perform_substitutions(
                        context, launch.utilities.normalize_to_list_of_substitutions(value))
                walk(entity.launch_description_source.get_launch_description(context)
                     .entities)
                continue
            sub = entity.visit(context)
            if sub:
                walk(sub)

    walk(description.entities)
    return nodes


@pytest.fixture
def source_prefix(tmp_path, monkeypatch):
    """Make an ament prefix whose share/rectifier_ros links to this checkout's files."""
    index = tmp_path / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / PACKAGE).write_text('')
    share = tmp_path / 'share' / PACKAGE
    share.mkdir()
    for sub in ('launch', 'config', 'rviz'):
        (share / sub).symlink_to(os.path.join(ROOT, sub))
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(
        [str(tmp_path)] + [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                           if p]))
    return share


@pytest.mark.parametrize('objective,rviz', [('', 'false'), ('shape_rate', 'true')])
def test_descriptions_load_with_launch(source_prefix, objective, rviz):
    launch = _launch_modules()
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    source = PythonLaunchDescriptionSource(os.path.join(LAUNCH_DIR, 'demo.launch.py'))
    description = source.get_launch_description(launch.LaunchContext())
    nodes = visit(launch, description, {'objective': objective, 'rviz': rviz})
    names = sorted(n.node_executable for n in nodes)
    expected = ['cpg_oscillator', 'gait_planner', 'plant_sim'] + (['rviz2'] if rviz == 'true'
                                                                  else [])
    assert names == sorted(expected)
