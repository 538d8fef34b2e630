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
The package's layers, read from its source: the import graph of every module of rectifier_ros.

Every ``*.py`` file under ``rectifier_ros/`` is parsed with :mod:`ast` (nothing
is imported).  Every ``import`` / ``from ... import`` statement counts, at
module level or inside a function, class or ``if``, and so does
``importlib.import_module('<literal>')``: an import deferred into a function
still runs, and a cycle through it is still a cycle.  An import names the
deepest module of the package it reaches (``from .x import y`` is ``x.y`` when
that is a module, else ``x``); executing a module's parent packages first is
not counted as an edge.

Asserted:

* no cycle between modules (each cycle is reported as a path with file:line);
* ``kernels`` imports nothing of rectifier_ros outside ``kernels``;
* ``core`` imports nothing of rectifier_ros outside ``core`` and ``kernels``;
* ``core``, ``kernels`` and ``models`` import no ROS client library or message package.
"""

import ast
import os

import pytest

PACKAGE = 'rectifier_ros'
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Top-level distributions that belong to ROS 2 (never in the numerical layers).
ROS_TOPS = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'geometry_msgs',
            'sensor_msgs', 'nav_msgs', 'diagnostic_msgs', 'visualization_msgs', 'tf2_ros',
            'launch', 'launch_ros', 'ament_index_python')
#: Layer -> the layers of rectifier_ros it may import (itself included); docs/architecture.md.
_NUMERICS = ('core', 'kernels')
ALLOWED = {
    'kernels': ('kernels',),
    'core': _NUMERICS,
    'models': ('models',) + _NUMERICS,
    'scenarios': ('scenarios', 'models') + _NUMERICS,
    'plots': ('plots', 'scenarios', 'models') + _NUMERICS,
    'refine': ('refine', 'models') + _NUMERICS,
    'sweep': ('sweep', 'plots', 'scenarios', 'models') + _NUMERICS,
    'commands': ('commands', 'refine', 'sweep', 'plots', 'scenarios', 'models') + _NUMERICS,
    'cli': ('cli', 'commands', 'scenarios', 'models') + _NUMERICS,
}
NUMERICAL = ('core', 'kernels', 'models')


def discover(root, package):
    """Return ``{module name: path}`` of every ``.py`` file of ``package`` under ``root``."""
    modules = {}
    base = os.path.join(root, package)
    for directory, subdirs, files in os.walk(base):
        subdirs[:] = sorted(d for d in subdirs if d != '__pycache__' and not d.startswith('.'))
        for name in sorted(files):
            if not name.endswith('.py'):
                continue
            path = os.path.join(directory, name)
            parts = os.path.relpath(path, root)[:-3].split(os.sep)
            if parts[-1] == '__init__':
                parts = parts[:-1]
            modules['.'.join(parts)] = path
    return modules


def _nearest(name, modules):
    """Return the deepest module of ``modules`` that ``name`` is or lies in, or None."""
    parts = name.split('.')
    while parts:
        candidate = '.'.join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def _literal_import_module(node):
    """Return the string of ``importlib.import_module('...')`` / ``import_module('...')``."""
    if not isinstance(node, ast.Call) or not node.args:
        return None
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, 'id', None)
    arg = node.args[0]
    if name in ('import_module', '__import__') and isinstance(arg, ast.Constant) \
            and isinstance(arg.value, str) and not arg.value.startswith('.'):
        return arg.value
    return None


def imports_of(module, path, modules, top=PACKAGE):
    """
    Return ``(internal, external)`` imports of one module.

    ``internal``: list of ``(target module, line)`` inside the package;
    ``external``: list of ``(top-level name, line)`` of everything else.
    """
    with open(path, encoding='utf-8') as f:
        tree = ast.parse(f.read(), filename=path)
    is_package = os.path.basename(path) == '__init__.py'
    package = module if is_package else module.rpartition('.')[0]
    internal, external = [], []

    def absolute(name, line):
        target = _nearest(name, modules)
        if target is not None:
            internal.append((target, line))
        elif name.split('.')[0] != top:
            external.append((name.split('.')[0], line))

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                absolute(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split('.')
                base = parts[:len(parts) - (node.level - 1)]
                source = '.'.join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            if source.split('.')[0] != top:
                external.append((source.split('.')[0], node.lineno))
                continue
            for alias in node.names:
                target = (f'{source}.{alias.name}' if f'{source}.{alias.name}' in modules
                          else _nearest(source, modules))
                if target is not None:
                    internal.append((target, node.lineno))
        else:
            name = _literal_import_module(node)
            if name is not None:
                absolute(name, node.lineno)
    return internal, external


def import_graph(root=ROOT, package=PACKAGE):
    """Return ``(modules, edges, external)``: edges ``{a: {b: line}}`` with a imports b."""
    modules = discover(root, package)
    edges, external = {}, {}
    for module, path in modules.items():
        internal, ext = imports_of(module, path, modules, package)
        edges[module] = {}
        for target, line in internal:
            if target != module:
                edges[module].setdefault(target, line)
        external[module] = ext
    return modules, edges, external


def strongly_connected(edges):
    """Return the strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def cycle_in(component, edges):
    """Return one cycle ``[a, b, ..., a]`` through the first module of a component."""
    members = set(component)
    start = component[0]
    paths = {start: [start]}
    frontier = [start]
    while frontier:                  # breadth-first: the shortest way back to start
        nxt = []
        for v in frontier:
            for w in sorted(edges[v]):
                if w == start:
                    return paths[v] + [start]
                if w in members and w not in paths:
                    paths[w] = paths[v] + [w]
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f'no cycle through {start} in {component}')


def describe_cycle(cycle, edges, modules, root=ROOT):
    """Return ``a (file:line) -> b (file:line) -> ... -> a`` for a report."""
    steps = []
    for a, b in zip(cycle, cycle[1:]):
        steps.append(f'{a} ({os.path.relpath(modules[a], root)}:{edges[a][b]} imports {b})')
    return ' -> '.join(steps)


def layer(module, package=PACKAGE):
    """Return the first component below the package (``core``, ``kernels``, ...)."""
    parts = module.split('.')
    return parts[1] if len(parts) > 1 and parts[0] == package else ''


def layer_violations(edges, modules, root=ROOT, package=PACKAGE):
    """Return ``module (file:line) imports target`` for imports a layer may not make."""
    bad = []
    for module, targets in sorted(edges.items()):
        allowed = ALLOWED.get(layer(module, package))
        if allowed is None:
            continue
        for target, line in sorted(targets.items()):
            if layer(target, package) not in allowed:
                bad.append(f'{module} ({os.path.relpath(modules[module], root)}:{line}) '
                           f'imports {target}')
    return bad


def ros_imports(external, modules, root=ROOT, package=PACKAGE):
    """Return the ROS imports of the numerical layers (:data:`NUMERICAL`)."""
    return [f'{m} ({os.path.relpath(modules[m], root)}:{line}) imports {top}'
            for m, ext in sorted(external.items()) if layer(m, package) in NUMERICAL
            for top, line in ext if top in ROS_TOPS]


@pytest.fixture(scope='module')
def graph():
    return import_graph()


def test_the_walk_finds_every_layer(graph):
    modules, edges, _ = graph
    for name in ('core', 'kernels', 'models', 'nodes'):
        assert any(layer(m) == name for m in modules), name
    # The graph is not empty: plants import kernels, nodes import core.
    assert any(layer(t) == 'kernels' for m in modules if layer(m) == 'core' for t in edges[m])
    assert any(layer(t) == 'core' for m in modules if layer(m) == 'nodes' for t in edges[m])


def test_no_import_cycles(graph):
    modules, edges, _ = graph
    cycles = [describe_cycle(cycle_in(c, edges), edges, modules)
              for c in strongly_connected(edges)]
    assert not cycles, 'import cycles:\n' + '\n'.join(cycles)


def test_each_layer_imports_only_the_layers_below_it(graph):
    modules, edges, _ = graph
    bad = layer_violations(edges, modules)
    assert not bad, 'imports across layers:\n' + '\n'.join(bad)


def test_numerical_layers_import_no_ros(graph):
    modules, _, external = graph
    bad = ros_imports(external, modules)
    assert not bad, 'ROS imports in the numerical layers:\n' + '\n'.join(bad)


SYNTHETIC = {
    'pkg/__init__.py': '',
    'pkg/core/__init__.py': '',
    'pkg/core/plant.py': 'import os\n\n\ndef kernel():\n    from ..kernels import c\n',
    'pkg/core/model.py': 'from . import plant\nif os:\n    import rclpy.node\n',
    'pkg/kernels/__init__.py': '',
    'pkg/kernels/c.py': 'from ..core.plant import helper\nfrom . import arrays\n',
    'pkg/kernels/arrays.py': 'import importlib\nimportlib.import_module("pkg.nodes.x")\n',
    'pkg/nodes/__init__.py': '',
    'pkg/nodes/x.py': 'import rclpy\nimport pkg.core.model\n',
}


def test_the_graph_sees_deferred_relative_and_literal_imports(tmp_path):
    # A synthetic package: a cycle through a function-level import (plant -> kernels.c ->
    # plant), one through importlib (arrays -> nodes.x -> core.model -> plant -> c -> arrays),
    # kernels modules importing core and nodes, and a conditional rclpy import in core.
    for rel, text in SYNTHETIC.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    root = str(tmp_path)
    modules, edges, external = import_graph(root, 'pkg')
    assert edges['pkg.core.plant'] == {'pkg.kernels.c': 5}
    assert edges['pkg.kernels.c'] == {'pkg.core.plant': 1, 'pkg.kernels.arrays': 2}
    assert edges['pkg.kernels.arrays'] == {'pkg.nodes.x': 2}
    assert external['pkg.nodes.x'] == [('rclpy', 1)]
    components = strongly_connected(edges)
    assert components == [['pkg.core.model', 'pkg.core.plant', 'pkg.kernels.arrays',
                           'pkg.kernels.c', 'pkg.nodes.x']]
    cycle = cycle_in(components[0], edges)
    assert cycle == ['pkg.core.model', 'pkg.core.plant', 'pkg.kernels.c',
                     'pkg.kernels.arrays', 'pkg.nodes.x', 'pkg.core.model']
    text = describe_cycle(cycle, edges, modules, root)
    assert f'pkg.core.plant ({os.path.join("pkg", "core", "plant.py")}:5 imports ' \
           'pkg.kernels.c)' in text
    assert [b.split(' ')[0] + ' -> ' + b.split(' ')[-1]
            for b in layer_violations(edges, modules, root, 'pkg')] == [
        'pkg.kernels.arrays -> pkg.nodes.x', 'pkg.kernels.c -> pkg.core.plant']
    assert [b.split(' ')[0] + ' ' + b.split(' ')[-1]
            for b in ros_imports(external, modules, root, 'pkg')] == ['pkg.core.model rclpy']
