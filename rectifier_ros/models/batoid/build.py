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
Assemble the batoid's bilinear rectifier (2.6) from its parameters.

Ordering.  :math:`\theta = (z_{left}, z_{right}, \alpha_b, \beta_b, \gamma_b)`
(n = n_p + 3; the reference's n = n_p + 6 also counts w), l = n_p actuators,
one per joint, named ``<wing>_rRR_cCC``.  The reference swims along y; the
core wants the direction of motion first, so the velocity axes of the model
are ordered **(y, x, z)** (``info['axes']``).

Stiffness (4.7)-(4.8).  As printed, :math:`PE = \tfrac12 k c` is linear in
the curvature c, which is itself linear in z, so its Hessian (4.8) would
vanish; the elastic energy of a bent plate is quadratic, so we use
:math:`PE = \tfrac12 k (c_\parallel^2 + w_t c_\perp^2)` and
:math:`K = \sum k\,(\nabla c_\parallel\nabla c_\parallel^\top + w_t\nabla
c_\perp\nabla c_\perp^\top)`.  Likewise (4.13) is read as the Hessian of
:math:`\tfrac12\sum c^2`, so :math:`\vartheta^\top T_c\vartheta = \sum c^2`.
The second-order drag Q_2 (the reference's Q_1 of (3.3)) is the Taylor
coefficient of :math:`Q(\vartheta)`; ``quadratic_drag='hessian'`` doubles it
(the Hessian, the convention (4.8) and (4.13) use for K and T_c).
The printed stiffness location :math:`x_{i,j,a,b} = (x_{i,j} - x_{a,b})/2` is
half the separation (about d/2 from the origin for every pair); we read it as
the midpoint :math:`(x_{i,j} + x_{a,b})/2`.

Reductions (section 3.1.2).  The flat posture is mirror symmetric, so the
model splits into gaits with :math:`z_L = z_R` (pitch only, velocity axes
y, z) and :math:`z_L = -z_R` (roll only, axis y).  The reduced coordinates
are orthonormal, :math:`\theta = T\theta_r` with :math:`T^\top T = I`
(reduced wing coordinate = :math:`\sqrt2\,z_R`), so every objective and the
speed constraint take the same value in both models.
"""

import functools

import numpy as np
from scipy.linalg import block_diag

from . import data, geometry, grids, mass
from .mechanics import Mechanics
from ..registry import ModelBundle
from ...core.errors import InvalidModelError
from ...core.model import BilinearRectifier

#: Permutation of the inertial axes (x, y, z) into the model's (y, x, z).
AXIS_ORDER = (1, 0, 2)
AXIS_NAMES = ('y', 'x', 'z')
SIMPLE_SHAPES = {'high': (5, 15), 'low': (15, 5)}
BODY_ANGLES = ('yaw', 'roll', 'pitch')


def _grid(p):
    if p['grid'] == 'simple':
        rows, cols = SIMPLE_SHAPES[p['aspect']]
        rows = p['simple_rows'] or rows
        cols = p['simple_columns'] or cols
        return grids.simple_grid(rows, cols, root_x=0.5 * p['body_width'])
    return grids.species_grid(p['species'], p['grid'], stagger=p['stagger'])


def _wing_operators(wing, thickness, p, twist):
    """Per-wing heights, slopes, K, T_c and B blocks."""
    Sx, Sy, counts = geometry.slopes(wing)
    c_par, c_perp, pairs = geometry.curvature_operators(wing, Sx, Sy, p['curvature_frame'])
    where = pairs['mid'] if p['stiffness_at'] == 'midpoint' else wing.points[pairs['point']]
    if p['stiffness_mode'] == 'thickness':
        t = thickness(where[:, 0], where[:, 1])
        k = p['_k_coef'] * t
    else:
        k = np.full(pairs['kind'].size, p['_k_coef'])
    k = np.where(pairs['kind'] == 1, p['column_stiffness'] * k, k)
    k = np.tile(k, pairs['stacked'])
    K = c_par.T @ (k[:, None] * c_par) + twist * (c_perp.T @ (k[:, None] * c_perp))
    Tc = c_par.T @ c_par + twist * (c_perp.T @ c_perp)
    return {'M': geometry.heights(wing), 'Sx': Sx, 'Sy': Sy, 'K': K, 'Tc': Tc,
            'B': geometry.actuation(wing), 'counts': counts, 'pairs': int(k.size)}


def _fluid(p, length, width, spacing):
    rho, mu, vz, d = p['rho'], p['mu'], p['v_z'], spacing
    v_y = p['v_y'] or 2.0 * length
    c_n = p['c_n'] if p['c_n'] >= 0 else 1.5 * rho * vz * d ** 2
    c_t = p['c_t'] if p['c_t'] >= 0 else 1.35 * d * np.sqrt(rho * mu * d * vz)
    a_b = p['a_b'] if p['a_b'] >= 0 else 0.0015 * rho * v_y * width * length
    if c_n <= c_t:
        raise InvalidModelError(
            f'c_n ({c_n:.4g}) must exceed c_t ({c_t:.4g}): anisotropic drag is what rectifies')
    return c_n, c_t, a_b, v_y


def _body(p, thickness, grid, length):
    y0, y1 = grid.y_range()
    plate = mass.body_from_thickness(thickness, p['rho'], p['body_width'], length,
                                     0.5 * (y0 + y1))
    inertia = list(p['body_inertia'])
    if inertia and (len(inertia) != 3 or min(inertia) <= 0):
        raise InvalidModelError(
            f'body_inertia must be empty or three positive values [Jx, Jy, Jz], got {inertia}')
    m_b = p['body_mass'] or plate.mass
    if not inertia:
        inertia = [j * m_b / plate.mass for j in plate.inertia]
    source = 'thickness plate' if not p['body_mass'] and not p['body_inertia'] else 'given'
    return mass.Body(m_b, plate.y, tuple(inertia), source)


def resolve(p):
    """Add derived settings: stiffness coefficient, twist weight, body length."""
    p = dict(p)
    simple = p['grid'] == 'simple'
    family = 'radial' if p['grid'].startswith('radial') else 'rect'
    table = data.STIFFNESS[family]
    if family == 'radial' and p['curvature_frame'] == 'local':
        table = data.STIFFNESS_RADIAL_LOCAL
    p['_k_coef'] = p['stiffness_coefficient'] or table[p['stiffness_mode']]
    p['_twist'] = p['twist_weight'] if p['twist_weight'] >= 0 else (0.0 if simple else 1.0)
    return p


def mechanics_of(p):
    """Build grid, per-wing operators, masses, fluid coefficients and Mechanics."""
    p = resolve(p)
    grid = _grid(p)
    simple = grid.kind == 'simple'
    thickness = mass.thickness_for(p['species'], p['simple_thickness'] if simple else None)
    length = (p['body_length'] or
              (grid.right.n_rows * grid.spacing if simple else data.BODY_LENGTH[p['species']]))
    ops = [_wing_operators(w, thickness, p, p['_twist']) for w in grid.wings]
    big = {key: block_diag(*(o[key] for o in ops)) for key in ('M', 'Sx', 'Sy', 'K', 'Tc', 'B')}
    pts = grid.points()
    m_pts, t_pts = mass.point_masses(thickness, pts, p['rho'], grid.spacing)
    c_n, c_t, a_b, v_y = _fluid(p, length, p['body_width'], grid.spacing)
    body = _body(p, thickness, grid, length)
    N = grid.n_points
    mech = Mechanics(pts, big['M'], big['Sx'], big['Sy'], m_pts, np.full(N, c_n),
                     np.full(N, c_t), body, a_b, p['body_dof'])
    return {'p': p, 'grid': grid, 'ops': ops, 'big': big, 'mech': mech, 'thickness': t_pts,
            'masses': m_pts, 'body': body, 'fluid': (c_n, c_t, a_b, v_y), 'length': length}


def full_matrices(parts):
    """All (2.6) matrices of the full model, velocity axes ordered (y, x, z)."""
    mech, big, p = parts['mech'], parts['big'], parts['p']
    N, n = mech.N, mech.n
    K = np.zeros((n, n))
    K[:N, :N] = big['K']
    Tc = np.zeros((n, n))
    Tc[:N, :N] = big['Tc']
    B = np.zeros((n, N))
    B[:N] = big['B']
    J = mech.inertia()
    D = mech.damping() + p['d2'] * K
    ax = list(AXIS_ORDER)
    Lam = mech.coupling_slopes()[ax]
    A0 = mech.coupling0()[:, ax]
    Q0, Q1, Q2 = mech.drag_expansion()
    Q0, Q1, Q2 = Q0[np.ix_(ax, ax)], Q1[ax][:, ax], Q2[ax][:, ax]
    if p['quadratic_drag'] == 'hessian':
        Q2 = 2.0 * Q2
    return {'J': J, 'D': D, 'K': K, 'B': B, 'Lambda': Lam, 'A0': A0, 'Q0': Q0, 'Q1': Q1,
            'Q2': Q2, 'Tc': Tc}


def embedding(parts, reduction):
    """(T, Tu, kept axes, names): theta = T theta_r, u = Tu u_r, orthonormal."""
    grid, mech = parts['grid'], parts['mech']
    Nw = grid.right.size
    N, n = mech.N, mech.n
    right = grid.right.names()
    if reduction == 'full':
        names = grid.names() + (list(BODY_ANGLES) if mech.free else [])
        return np.eye(n), np.eye(N), [0, 1, 2] if mech.free else [0], names, grid.names()
    sign = 1.0 if reduction == 'symmetric' else -1.0
    tag = 'sym' if reduction == 'symmetric' else 'anti'
    angle = 2 if reduction == 'symmetric' else 1            # pitch | roll
    r = Nw + (1 if mech.free else 0)
    T = np.zeros((n, r))
    idx = np.arange(Nw)
    T[idx, idx] = sign / np.sqrt(2.0)                       # left wing
    T[Nw + idx, idx] = 1.0 / np.sqrt(2.0)                   # right wing
    names = [f'{tag}_{nm[len("right_"):]}' for nm in right]
    if mech.free:
        T[N + angle, Nw] = 1.0
        names.append(BODY_ANGLES[angle])
    Tu = T[:N, :Nw]
    if not mech.free:
        kept = [0]
    else:
        kept = [0, 2] if reduction == 'symmetric' else [0]   # (y, z) | (y)
    return T, Tu, kept, names, names[:Nw]


def reduce(mats, T, Tu, kept):
    """Restrict the (2.6) matrices to theta = T theta_r, u = Tu u_r and axes ``kept``."""
    def sand(M):
        return T.T @ M @ T
    out = {'J': sand(mats['J']), 'D': sand(mats['D']), 'K': sand(mats['K']),
           'Tc': sand(mats['Tc']), 'B': T.T @ mats['B'] @ Tu}
    out['Lambda'] = np.stack([sand(mats['Lambda'][a]) for a in kept])
    out['A0'] = T.T @ mats['A0'][:, kept]
    out['Q0'] = mats['Q0'][np.ix_(kept, kept)]
    out['Q1'] = mats['Q1'][np.ix_(kept, kept)] @ T
    out['Q2'] = T.T @ mats['Q2'][np.ix_(kept, kept)] @ T
    return out


def build(params):
    """Build the batoid :class:`ModelBundle` from complete parameters (see PARAMETERS)."""
    parts = mechanics_of(params)
    p, grid, mech = parts['p'], parts['grid'], parts['mech']
    mats = full_matrices(parts)
    T, Tu, kept, names, act_names = embedding(parts, p['reduction'])
    red = reduce(mats, T, Tu, kept) if p['reduction'] != 'full' else mats
    label = (f'batoid {grid.name}' + ('' if p['reduction'] == 'full' else f' {p["reduction"]}')
             + ('' if mech.free else ' (surge-only body)'))
    model = BilinearRectifier(
        J=red['J'], D=red['D'], K=red['K'], B=red['B'], Lambda=red['Lambda'], Q0=red['Q0'],
        m=mech.m, A0=red['A0'], Q1=red['Q1'], Q2=red['Q2'], shape_names=names,
        actuator_names=act_names, weights={'curvature': red['Tc']}, name=label)
    info, extras = _describe(parts, mats, T, Tu, kept, model)
    bundle = ModelBundle(bilinear=model, nonlinear=None, info=info, extras=extras)
    from . import analyses     # late import: analyses builds models through the registry
    extras['gait_metrics'] = functools.partial(analyses.gait_metrics, bundle)
    extras['amplitude_measures'] = {'tip': analyses.tip_measure(bundle)}
    return bundle


def _describe(parts, mats, T, Tu, kept, model):
    p, grid, mech = parts['p'], parts['grid'], parts['mech']
    c_n, c_t, a_b, v_y = parts['fluid']
    Nw = grid.right.size
    reduced = p['reduction'] != 'full'
    if reduced:
        tip = grid.right.tip()
        edge = grid.right.edge()
        scale = 1.0 / np.sqrt(2.0)
    else:
        off = grid.left.size
        tip = np.concatenate((grid.left.tip(), off + grid.right.tip()))
        edge = off + grid.right.edge()
        scale = 1.0
    residual = float(np.linalg.norm(mats['A0'][:, 0] * v_y))
    species = None if grid.kind == 'simple' else p['species']
    obs = data.OBSERVED.get(species)
    info = {
        'family': 'batoid', 'grid': grid.name, 'grid_kind': grid.kind, 'species': species,
        'reduction': p['reduction'], 'body_dof': p['body_dof'],
        'n': model.n, 'n_points': grid.n_points, 'points_per_wing': Nw,
        'n_actuators': model.n_actuators, 'axes': [AXIS_NAMES[a] for a in kept],
        'total_mass': mech.m, 'wing_mass': float(parts['masses'].sum()),
        'body': {'mass': parts['body'].mass, 'inertia': list(parts['body'].inertia),
                 'y': parts['body'].y, 'source': parts['body'].source,
                 'length': parts['length'], 'width': p['body_width']},
        'fluid': {'c_n': c_n, 'c_t': c_t, 'a_b': a_b, 'v_y': v_y, 'a_1': model.a1,
                  'quadratic_drag': p['quadratic_drag']},
        'stiffness': {'mode': p['stiffness_mode'], 'coefficient': p['_k_coef'],
                      'at': p['stiffness_at'], 'column_factor': p['column_stiffness'],
                      'twist_weight': p['_twist'], 'd2': p['d2']},
        'speed_nominal': v_y,
        'nominal_residual': residual,
        'tip_indices': [int(i) for i in tip], 'tip_scale': scale,
        'half_span': float(np.abs(grid.right.joints[grid.right.tip(), 0]).max()),
        'edge_indices': [int(i) for i in edge],
        'observed': None if obs is None else
        {'frequency': obs[0], 'tip_amplitude': obs[1], 'phase_lag': obs[2]},
        'normals': parts['ops'][1]['counts'],
        'actuator_unit': 'm',
        'basic_weight': 'curvature',
        'basic_subspace': [i for i in range(model.n) if np.any(model.B[i] != 0)],
        'angle_indices': [i for i in range(model.n) if not np.any(model.B[i] != 0)],
        'suggested_method': 'BDF' if p['d2'] > 0 else 'rk4',
        'parameters': {k: v for k, v in p.items() if not k.startswith('_')},
    }
    extras = {'grid': grid, 'T_c': model.weights['curvature'], 'embedding': T,
              'input_embedding': Tu, 'mechanics': mech, 'full_matrices': mats,
              'thickness': parts['thickness'], 'masses': parts['masses']}
    return info, extras
