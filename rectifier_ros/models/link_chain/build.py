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

r"""
Build the link chain's :class:`~rectifier_ros.models.registry.ModelBundle` from its parameters.

:func:`build` turns the resolved :data:`~.params.PARAMETERS` into a uniform
chain (total mass and length fixed when ``n_links`` changes:
:math:`m_i = m/n`, :math:`\ell_i = \ell/(2n)`, :math:`J_i = m_i\ell_i^2/3`
unless the inertia is explicit), its nominal posture and, when a speed is
given, the posture check or the stiffness of (2.5); then the bilinear
rectifier (2.6) about that posture and the nonlinear plant (2.3) with the
same stiffness and actuators, in the world frame or (``frame: body``) in the
body frame of :mod:`.body_frame` and :mod:`.body_bilinear`.

The bilinear rectifier does not depend on the nominal speed unless the
stiffness is solved from the posture, so a process keeps the last few
(:data:`CACHE_SIZE`) by the parameters they are built from: a sweep over
speeds builds the chain's matrices once.  Bundles built from one entry
share its (frozen) :class:`LinkChain` and
:class:`~rectifier_ros.core.model.BilinearRectifier`; the plant, which holds
work buffers, is built for every bundle.
"""

import json

import numpy as np

from .bilinear import bilinearize
from .body_bilinear import body_bilinearize
from .body_frame import BodyFramePlant
from .model import LinkChain
from .plant import actuated_columns, LinkChainPlant
from .posture import bow_posture, check_posture, nominal_stiffness, straight_posture
from ..registry import ModelBundle
from ...core.errors import InvalidModelError


def _joint_values(values, n, name):
    """[] -> zeros, [x] -> uniform, n-1 values -> as given; all >= 0."""
    values = list(values)
    if not values:
        return np.zeros(n - 1)
    if len(values) not in (1, n - 1):
        raise InvalidModelError(f'{name} has {len(values)} values; expected 0, 1 or {n - 1} '
                                f'(one per joint of {n} links)')
    arr = np.full(n - 1, float(values[0])) if len(values) == 1 else np.array(values, float)
    if np.any(arr < 0):
        i = int(np.argmax(arr < 0))
        raise InvalidModelError(f'{name}[{i}] = {arr[i]} must be >= 0')
    return arr


def posture_from_parameters(params, n):
    """Return the nominal posture eta (n,) chosen by ``posture``, ``eta``, ``bow_end_angle``."""
    kind = params['posture']
    if kind == 'straight':
        if params['eta']:
            raise InvalidModelError('eta is given but posture is "straight"; set posture: '
                                    'explicit to use it')
        return straight_posture(n)
    if kind == 'bow':
        return bow_posture(n, params['bow_end_angle'])
    eta = np.array(params['eta'], dtype=float)
    if eta.size != n:
        raise InvalidModelError(f"eta has {eta.size} values; posture 'explicit' needs one link "
                                f'angle per link ({n})')
    return eta


#: Chains and bilinear rectifiers kept per process (first in, first out).
CACHE_SIZE = 8
#: Parameters the bilinear rectifier does not depend on (without stiffness_from_posture).
_SPEED_PARAMETERS = ('nominal_speed', 'posture_strict', 'posture_tolerance')
_CACHE = {}


def _cached(key, make):
    """Return ``_CACHE[key]``, calling ``make()`` to fill it the first time."""
    key = json.dumps(key, sort_keys=True, default=repr)
    value = _CACHE.get(key)
    if value is None:
        value = make()
        if len(_CACHE) >= CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = value
    return value


def build(params):
    """
    Build the link chain :class:`ModelBundle` from resolved family parameters.

    ``bilinear`` is the rectifier (2.6) about the nominal posture,
    ``nonlinear`` the :class:`LinkChainPlant` (2.3) with the same stiffness and
    actuators, ``info`` the posture check of (2.5) and the choices made.
    """
    n = int(params['n_links'])
    if params['inertia_rule'] == 'explicit':
        if params['link_inertia'] <= 0:
            raise InvalidModelError("link_inertia must be > 0 when inertia_rule is 'explicit'")
        inertia = params['link_inertia']
    else:
        inertia = None
    damping = _joint_values(params['joint_damping'], n, 'joint_damping')
    stiffness = _joint_values(params['joint_stiffness'], n, 'joint_stiffness')
    chain_key = ('chain', n, params['mass'], params['length'], params['cn_per_half_length'],
                 params['ct_per_half_length'], list(stiffness), list(damping), inertia,
                 params['posture'])
    chain = _cached(chain_key, lambda: LinkChain.uniform(
        n, params['mass'], params['length'], params['cn_per_half_length'],
        params['ct_per_half_length'], stiffness=stiffness, damping=damping, inertia=inertia,
        name=f'link chain ({params["posture"]})'))
    eta = posture_from_parameters(params, n)
    nu = params['nominal_speed']
    tol = params['posture_tolerance']
    info = {'n_links': n, 'mass': chain.m, 'length': chain.length,
            'posture': params['posture'], 'eta': [float(x) for x in eta],
            'stiffness_rest_angle': 0.0, 'nominal_speed': nu}
    if params['stiffness_from_posture']:
        if nu == 0:
            raise InvalidModelError('stiffness_from_posture needs a nonzero nominal_speed '
                                    '(the scenario loader passes the scenario speed)')
        check = nominal_stiffness(chain, eta, nu)
        chain = chain.with_stiffness(check.stiffness)
    elif nu != 0:
        check = check_posture(chain, eta, nu)
    else:
        check = None
    if check is not None:
        info['posture_check'] = check.summary()
        problems = check.problems(tol)
        info['posture_problems'] = problems
        if problems and params['posture_strict']:
            raise InvalidModelError(f'posture {params["posture"]!r} at nominal_speed {nu} m/s: '
                                    + '; '.join(problems)
                                    + ' (posture_strict: false accepts it)')
    cols = actuated_columns(n, params['actuated_joints'] or None)
    names = tuple(f'{params["joint_prefix"]}{k + 1}' for k in cols)
    if len(set(names)) != len(names) or not all(names):
        raise InvalidModelError(f'joint_prefix {params["joint_prefix"]!r} gives invalid names')
    actuated = [int(k) + 1 for k in cols]
    info['actuated_joints'] = actuated
    label = f'link chain n={n} ({params["posture"]})'
    info['frame'] = params['frame']
    extras = {'chain': chain}
    if params['frame'] == 'body':
        def make():
            return body_bilinearize(chain, eta, actuated_joints=actuated,
                                    actuator_names=names, name=f'{label}, body frame')
        plant = BodyFramePlant(chain, eta, actuated_joints=actuated, actuator_names=names)
        info['yaw_radius'] = plant.frame.yaw_radius
        extras['body_frame'] = plant.frame
    else:
        def make():
            return bilinearize(chain, eta, actuated_joints=actuated, actuator_names=names,
                               name=label)
        plant = LinkChainPlant(chain, eta, actuated_joints=actuated, actuator_names=names)
    if params['stiffness_from_posture']:   # the stiffness, hence the model, depends on nu
        bilinear = make()
    else:
        bilinear = _cached(('bilinear', {k: v for k, v in params.items()
                                         if k not in _SPEED_PARAMETERS}), make)
    return ModelBundle(bilinear=bilinear, nonlinear=plant, info=info, extras=extras)
