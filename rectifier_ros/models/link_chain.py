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
The link chain rectifier (section 3.2.2, appendix 6.2) as a model family.

The pieces live in small modules:

* :mod:`.link_chain_model`: :class:`LinkChain` (per-link parameters, the
  matrices of appendix 6.2, link positions for plots);
* :mod:`.link_chain_plant`: :class:`LinkChainPlant`, the fully nonlinear
  equations of motion (2.3) as a fast :class:`~rectifier_ros.core.plant.Plant`;
* :mod:`.link_chain_bilinear`: the bilinear rectifier (2.6) at any posture,
  the literal appendix formulas and the straight-posture shortcut;
* :mod:`.link_chain_posture`: nominal postures and stiffness from (2.5).

This module adds the family API of :mod:`rectifier_ros.models.registry`:
:data:`PARAMETERS` and :func:`build`.  The chain is uniform: total mass and
length stay fixed when ``n_links`` changes (:math:`m_i = m/n`,
:math:`\ell_i = \ell/(2n)`, :math:`J_i = m_i\ell_i^2/3`).
"""

import numpy as np

from .link_chain_bilinear import (appendix_matrices, bilinear_matrices, bilinearize,
                                  straight_matrices)
from .link_chain_model import joint_matrices, LinkChain
from .link_chain_plant import actuated_columns, LinkChainPlant
from .link_chain_posture import (bow_posture, check_posture, nominal_stiffness, POSTURE_RTOL,
                                 PostureCheck, straight_posture)
from .registry import ModelBundle, ParameterSpec
from ..core.errors import InvalidModelError

__all__ = [
    'PARAMETERS', 'build', 'LinkChain', 'LinkChainPlant', 'PostureCheck', 'appendix_matrices',
    'actuated_columns', 'bilinear_matrices', 'bilinearize', 'bow_posture', 'check_posture',
    'joint_matrices', 'nominal_stiffness', 'straight_matrices', 'straight_posture',
    'posture_from_parameters',
]

PARAMETERS = (
    ParameterSpec('n_links', 18, 'number of links n (total mass and length stay fixed)',
                  min=2, max=2000),
    ParameterSpec('mass', 0.0011, 'total mass m (kg); m_i = m/n', min=1e-15),
    ParameterSpec('length', 0.1073, 'total length (m); half-length of a link l_i = length/(2n)',
                  min=1e-12),
    ParameterSpec('cn_per_half_length', 0.8,
                  'normal drag c_n,i = cn_per_half_length * l_i, l_i the HALF-length '
                  '(N s/m^2; appendix 6.2: 0.8)', min=1e-15),
    ParameterSpec('ct_per_half_length', 0.1,
                  'tangential drag c_t,i = ct_per_half_length * l_i, l_i the HALF-length '
                  '(N s/m^2; appendix 6.2: 0.1)', min=0.0),
    ParameterSpec('inertia_rule', 'rod',
                  "link inertia: 'rod' = m_i l_i^2/3 (uniform rod of length 2 l_i), "
                  "'explicit' = link_inertia", choices=('rod', 'explicit')),
    ParameterSpec('link_inertia', 0.0,
                  'inertia of every link about its centre (kg m^2) when inertia_rule is '
                  '"explicit"', min=0.0),
    ParameterSpec('joint_stiffness', [], 'joint stiffness k_i (N m/rad): [] = none, one value '
                  'for all joints, or n-1 values; ignored if stiffness_from_posture',
                  kind='double_array'),
    ParameterSpec('joint_damping', [], 'joint damping d_i (N m s/rad): [] = none, one value '
                  'or n-1 values', kind='double_array'),
    ParameterSpec('posture', 'straight',
                  "nominal posture: 'straight' (eta = 0), 'bow' (eta linear from "
                  "pi - bow_end_angle to bow_end_angle) or 'explicit' (eta)",
                  choices=('straight', 'bow', 'explicit')),
    ParameterSpec('eta', [], "link angles (rad, n values) when posture is 'explicit'",
                  kind='double_array'),
    ParameterSpec('bow_end_angle', 0.068, 'end angle of the bow posture (rad)',
                  min=-np.pi, max=np.pi),
    ParameterSpec('stiffness_from_posture', False,
                  'solve the joint stiffness from the first condition of (2.5) at '
                  'nominal_speed'),
    ParameterSpec('nominal_speed', 0.0,
                  'speed nu (m/s) of v_o = nu e_1 for (2.5); the scenario loader sets it to '
                  'the scenario speed; 0 = not given', min=-100.0, max=100.0),
    ParameterSpec('posture_strict', True,
                  'reject a posture that is not nominal at nominal_speed (residual, normal '
                  'drag or negative stiffness beyond posture_tolerance)'),
    ParameterSpec('posture_tolerance', POSTURE_RTOL,
                  'relative tolerance of the nominal-posture checks', min=0.0, max=1.0),
    ParameterSpec('actuated_joints', [],
                  'actuated joints as 1-based joint numbers (joint i joins links i and i+1); '
                  '[] = all', kind='double_array'),
    ParameterSpec('joint_prefix', 'joint_', 'actuator names are <joint_prefix><joint number>'),
)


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
    chain = LinkChain.uniform(n, params['mass'], params['length'],
                              params['cn_per_half_length'], params['ct_per_half_length'],
                              stiffness=stiffness, damping=damping, inertia=inertia,
                              name=f'link chain ({params["posture"]})')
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
    bilinear = bilinearize(chain, eta, actuated_joints=actuated, actuator_names=names,
                           name=f'link chain n={n} ({params["posture"]})')
    plant = LinkChainPlant(chain, eta, actuated_joints=actuated, actuator_names=names)
    return ModelBundle(bilinear=bilinear, nonlinear=plant, info=info,
                       extras={'chain': chain})
