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

"""Batoid model (chapter 4): grids, geometry, energy, bilinearization, reductions."""

import numpy as np
import pytest

from rectifier_ros.core.errors import InvalidModelError
from rectifier_ros.models.batoid import data, geometry, grids, rotation
from rectifier_ros.models.batoid.build import mechanics_of
from rectifier_ros.models.registry import build_model, resolve_parameters

SMALL = {'grid': 'simple', 'simple_rows': 3, 'simple_columns': 4}


@pytest.fixture(scope='module')
def radial():
    """Atlantic radial grid, full 6-DOF body (n = 167): fast enough for dense checks."""
    return build_model('batoid', {'species': 'atlantic', 'grid': 'radial'})


# -- grids (Tables 4.1 and 4.2) ---------------------------------------------------------
@pytest.mark.parametrize('species, kind, per_wing, rows', [
    ('atlantic', 'rect', 99, 21), ('butterfly', 'rect', 88, 15), ('cownose', 'rect', 106, 16),
    ('atlantic', 'radial', 82, 20), ('cownose', 'radial', 90, 15),
    ('cownose', 'radial_shifted', 90, 15)])
def test_grid_sizes_match_the_tables(species, kind, per_wing, rows):
    g = grids.species_grid(species, kind)
    assert g.left.size == g.right.size == per_wing
    assert g.right.n_rows == rows
    # the left wing is the mirror image of the right one
    np.testing.assert_array_equal(g.left.joints * [-1, 1], g.right.joints)
    # joints are spaced d along each row (the first segment is shorter when staggered)
    w = g.right
    has = w.prev >= 0
    seg = np.linalg.norm(w.joints[has] - w.joints[w.prev[has]], axis=1)
    np.testing.assert_allclose(seg, data.SPACING, rtol=1e-12)


def test_rect_grid_starts_at_3cm_and_radial_rows_follow_their_angles():
    g = grids.species_grid('cownose', 'rect')
    np.testing.assert_allclose(g.right.roots[:, 0], 0.03)
    np.testing.assert_allclose(np.diff(g.right.roots[:, 1]), -0.01, atol=1e-15)
    r = grids.species_grid('atlantic', 'radial').right
    first = r.col == 1
    d = r.joints[first] - r.roots[r.row[first]]
    angles = [a for _, _, _, a in data.radial_rows('atlantic')]
    np.testing.assert_allclose(np.arctan2(d[:, 1], d[:, 0]), angles, atol=1e-12)


def test_shifted_grid_staggers_alternate_rows_by_half_a_segment():
    g = grids.species_grid('cownose', 'radial_shifted', stagger=0.5).right
    first = g.col == 1
    radius = np.linalg.norm(g.joints[first] - g.roots[g.row[first]], axis=1)
    np.testing.assert_allclose(radius, np.where(np.arange(15) % 2, 0.005, 0.01), rtol=1e-12)


def test_unknown_grid_combinations_name_the_field():
    with pytest.raises(InvalidModelError, match='radial'):
        build_model('batoid', {'species': 'butterfly', 'grid': 'radial'})
    with pytest.raises(InvalidModelError, match='grid'):
        build_model('batoid', {'grid': 'hexagonal'})


# -- normals and curvature (4.4)-(4.8), (4.13) ---------------------------------------------
@pytest.mark.parametrize('species, kind', [('atlantic', 'rect'), ('cownose', 'radial'),
                                           ('cownose', 'radial_shifted')])
def test_linear_slopes_equal_the_four_cross_product_normal(species, kind):
    """(4.6) is exact: with n_r = -n_l the slopes of (4.4) are linear in z."""
    rng = np.random.default_rng(3)
    for w in grids.species_grid(species, kind).wings:
        Sx, Sy, counts = geometry.slopes(w)
        assert counts['isolated'] == 0
        assert counts['edge_up_only'] + counts['edge_down_only'] > 0      # edge rule used
        z = 0.05 * rng.normal(size=w.size)        # large deflections: still exact
        n = geometry.normal_4_4(w, z)
        np.testing.assert_allclose(-n[:, :2] / n[:, 2:], np.column_stack((Sx @ z, Sy @ z)),
                                   rtol=1e-10, atol=1e-12)


def test_rect_curvatures_are_the_reference_ratios():
    """On a rectangular grid c_par, c_perp are c_xx, c_yx (rows) and c_yy, c_xy (columns)."""
    w = grids.species_grid('butterfly', 'rect').right
    Sx, Sy, _ = geometry.slopes(w)
    c_par, c_perp, pairs = geometry.curvature_operators(w, Sx, Sy)
    z = np.random.default_rng(5).normal(size=w.size)
    sx, sy = Sx @ z, Sy @ z
    for q, (p, o, kind) in enumerate(zip(pairs['point'], pairs['other'], pairs['kind'])):
        dsx = sx[p] - (sx[o] if o >= 0 else 0.0)
        dsy = sy[p] - (sy[o] if o >= 0 else 0.0)
        other = w.joints[o] if o >= 0 else w.roots[w.row[p]]
        dx, dy = w.joints[p] - other
        if kind == 0:   # row pair: dy = 0, the printed c_xy, c_yy are 0/0 and dropped
            assert dy == 0
            bend, twist = dsx / dx, dsy / dx
        else:
            assert abs(dx) < 1e-15
            bend, twist = dsy / dy, dsx / dy
        assert c_par[q] @ z == pytest.approx(bend, rel=1e-12, abs=1e-9)
        assert abs(c_perp[q] @ z) == pytest.approx(abs(twist), rel=1e-12, abs=1e-9)


def test_stiffness_is_the_hessian_of_the_curvature_energy():
    """K = sum k (grad c grad c^T): z^T K z / 2 equals sum k c^2 / 2 (our reading of (4.7))."""
    parts = mechanics_of(resolve_parameters('batoid', {'species': 'cownose'}))
    wing = parts['grid'].right
    ops = parts['ops'][1]
    Sx, Sy, _ = geometry.slopes(wing)
    c_par, c_perp, pairs = geometry.curvature_operators(wing, Sx, Sy)
    from rectifier_ros.models.batoid import mass
    t = mass.thickness_for('cownose')(pairs['mid'][:, 0], pairs['mid'][:, 1])
    k = data.STIFFNESS['rect']['thickness'] * t
    z = np.random.default_rng(2).normal(size=wing.size) * 1e-3
    energy = 0.5 * np.sum(k * ((c_par @ z) ** 2 + (c_perp @ z) ** 2))
    assert 0.5 * z @ ops['K'] @ z == pytest.approx(energy, rel=1e-12)
    assert z @ ops['Tc'] @ z == pytest.approx(np.sum((c_par @ z) ** 2 + (c_perp @ z) ** 2),
                                              rel=1e-12)
    # clamped root: both are positive definite on the wing
    assert np.linalg.eigvalsh(ops['K'])[0] > 0
    assert np.linalg.eigvalsh(ops['Tc'])[0] > 0


def test_actuation_matrix_is_the_row_second_difference(radial):
    """B = [T^T T^T; 0] (4.9): phi = B^T theta is z_j - 2 z_{j-1} + z_{j-2} along each row."""
    m = radial.bilinear
    grid = radial.extras['grid']
    z = np.random.default_rng(1).normal(size=grid.n_points)
    theta = np.concatenate((z, [0.1, 0.2, 0.3]))
    phi = m.B.T @ theta
    w = grid.left

    def zz(k):
        return z[k] if k >= 0 else 0.0
    expect = [zz(k) - 2 * zz(w.prev[k]) + zz(w.prev[w.prev[k]] if w.prev[k] >= 0 else -1)
              for k in range(w.size)]
    np.testing.assert_allclose(phi[:w.size], expect, rtol=1e-12, atol=1e-15)
    assert m.actuator_names[0] == 'left_r01_c01' and 'right_r03_c02' in m.actuator_names
    assert m.shape_names[-3:] == ('yaw', 'roll', 'pitch')
    assert np.all(m.B[-3:] == 0)


# -- parameters of section 4.1.3 ---------------------------------------------------------
def test_fluid_coefficients_and_masses_follow_section_4_1_3():
    b = build_model('batoid', {'species': 'atlantic'})
    f = b.info['fluid']
    assert f['c_n'] == pytest.approx(3 * 1000 * 0.4 * 0.01 ** 2 / 2, rel=1e-12)
    assert f['c_t'] == pytest.approx(2.7 * 0.01 * np.sqrt(1000 * 1e-3 * 0.01 * 0.4) / 2,
                                     rel=1e-12)
    assert f['a_b'] == pytest.approx(0.003 * 1000 * 0.4 * 0.06 * 0.2 / 2, rel=1e-12)
    assert f['v_y'] == pytest.approx(0.4)
    # a_1 = Q(0)_yy: tangential drag of every point plus the body
    assert b.bilinear.a1 == pytest.approx(198 * f['c_t'] + f['a_b'], rel=1e-12)
    pts = b.extras['grid'].points()
    t = (2.5524 * pts[:, 0] ** 2 + 0.1753 * np.abs(pts[:, 0]) * pts[:, 1]
         - 1.3138 * pts[:, 1] ** 2 - 0.5488 * np.abs(pts[:, 0]) - 0.0231 * pts[:, 1] + 0.0348)
    np.testing.assert_allclose(b.extras['masses'], 1000 * 0.01 ** 2 * t, rtol=1e-12)
    total = b.extras['masses'].sum() + b.info['body']['mass']
    assert b.bilinear.m == pytest.approx(total, rel=1e-12)


def test_flat_posture_is_nominal_when_swimming_along_y(radial):
    """(2.5): no generalized force on theta at eta = 0 and v along y; drag along y only."""
    m = radial.bilinear
    assert radial.info['axes'] == ['y', 'x', 'z']
    assert radial.info['nominal_residual'] < 1e-15 * m.a1
    assert np.allclose(m.Q0, np.diag(np.diag(m.Q0)))


# -- kinetic energy (4.1)-(4.3) ------------------------------------------------------------
def _positions(mech, theta, w=np.zeros(3)):
    """Inertial positions of all masses from the exact kinematics r_k = w + R^T (p_k - c)."""
    z, phi = theta[:mech.N], theta[mech.N:]
    zeta = np.concatenate((mech.Mh @ z, [0.0]))
    xy = mech.q0[:, :2] + mech.com_xy
    p = np.column_stack((xy, zeta))
    c = mech.m_all @ p / mech.m
    return w + (p - c) @ rotation.rotation(phi)


def test_inertia_matches_the_kinetic_energy_of_the_exact_kinematics(radial):
    mech = radial.extras['mechanics']
    J = mech.inertia()
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(3):
        qd = rng.normal(size=mech.n)
        vel = (_positions(mech, h * qd) - _positions(mech, -h * qd)) / (2 * h)
        # the centre of mass stays at w
        assert np.abs(mech.m_all @ vel).max() < 1e-9 * np.abs(mech.m_all @ np.abs(vel)).max()
        omega = rotation.OMEGA0 @ qd[mech.N:]
        ke = 0.5 * np.sum(mech.m_all[:, None] * vel ** 2) \
            + 0.5 * omega @ (np.array(mech.body.inertia) * omega)
        # central differences of exact positions: O(h^2) ~ 1e-10 relative
        assert 0.5 * qd @ J @ qd == pytest.approx(ke, rel=1e-8)


# -- bilinearization (2.6) against finite differences of the exact forces ---------------------
@pytest.mark.parametrize('dof', ['free', 'surge'])
def test_bilinear_coefficients_match_finite_differences(dof):
    """
    Check Lambda = dA/dtheta, Q1 = dQ/dtheta and Q2 = Hessian/2 of the exact forces.

    Central differences with h = 1e-6 (truncation ~1e-10 relative) for the first
    derivatives, Richardson-extrapolated second differences for Q2.
    """
    params = resolve_parameters('batoid', {**SMALL, 'body_dof': dof})
    mech = mechanics_of(params)['mech']
    n = mech.n
    assert np.abs(mech.exact_coupling(np.zeros(n)) - mech.coupling0()).max() == 0
    assert np.allclose(mech.exact_damping(np.zeros(n)), mech.damping(), rtol=1e-14,
                       atol=1e-18)
    Lam = mech.coupling_slopes()
    _, Q1, Q2 = mech.drag_expansion()
    h = 1e-6
    E = np.eye(n)
    dA = np.stack([(mech.exact_coupling(h * E[b]) - mech.exact_coupling(-h * E[b])) / (2 * h)
                   for b in range(n)], axis=-1)
    np.testing.assert_allclose(np.moveaxis(dA, 1, 0), Lam, atol=1e-7 * np.abs(Lam).max())
    dQ = np.stack([(mech.exact_drag(h * E[b]) - mech.exact_drag(-h * E[b])) / (2 * h)
                   for b in range(n)], axis=-1)
    np.testing.assert_allclose(dQ, Q1, atol=1e-7 * np.abs(Q1).max())
    rng = np.random.default_rng(11)
    for _ in range(4):
        d = rng.normal(size=n)

        def sec(s):
            return (mech.exact_drag(s * d) - 2 * mech.exact_drag(0 * d)
                    + mech.exact_drag(-s * d)) / s ** 2
        rich = (4 * sec(5e-6) - sec(1e-5)) / 3
        pred = 2 * np.einsum('i,abij,j->ab', d, Q2, d)
        np.testing.assert_allclose(rich, pred, atol=1e-5 * np.abs(pred).max())


def test_thrust_needs_anisotropy():
    """With c_n = c_t the drag is isotropic: Lambda and the quadratic drag vanish."""
    b = build_model('batoid', {**SMALL, 'c_n': 0.001, 'c_t': 0.000999})
    iso = build_model('batoid', {**SMALL, 'c_n': 0.06})
    assert np.abs(b.bilinear.skew).max() < 1e-2 * np.abs(iso.bilinear.skew).max()
    with pytest.raises(InvalidModelError, match='c_n'):
        build_model('batoid', {**SMALL, 'c_n': 0.001, 'c_t': 0.002})


# -- reductions (section 3.1.2) ---------------------------------------------------------------
def test_reductions_are_orthonormal_restrictions_of_the_full_model(radial):
    mats = radial.extras['full_matrices']
    for red, axes in (('symmetric', ['y', 'z']), ('antisymmetric', ['y'])):
        b = build_model('batoid', {'species': 'atlantic', 'grid': 'radial', 'reduction': red})
        T = b.extras['embedding']
        np.testing.assert_allclose(T.T @ T, np.eye(T.shape[1]), atol=1e-15)
        m = b.bilinear
        assert b.info['axes'] == axes
        np.testing.assert_allclose(m.J, T.T @ mats['J'] @ T, rtol=1e-13, atol=1e-18)
        np.testing.assert_allclose(m.Lambda[0], T.T @ mats['Lambda'][0] @ T, atol=1e-14)
        # the subspace is invariant: the full J, D, K, Lambda_y map it into itself
        P = T @ T.T
        for key in ('J', 'D', 'K'):
            M = mats[key]
            np.testing.assert_allclose(P @ M @ T, M @ T, atol=1e-12 * np.abs(M).max())
        L = mats['Lambda'][0]
        np.testing.assert_allclose(P @ L @ T, L @ T, atol=1e-12 * np.abs(L).max())
    sym = build_model('batoid', {'species': 'atlantic', 'grid': 'radial',
                                 'reduction': 'symmetric'})
    assert sym.bilinear.actuator_names[0] == 'sym_r01_c01'
    assert sym.bilinear.shape_names[-1] == 'pitch'


def test_bad_parameters_are_rejected_with_the_field_name():
    with pytest.raises(InvalidModelError, match='body_inertia'):
        build_model('batoid', {**SMALL, 'body_inertia': [1e-3, 1e-3]})
    with pytest.raises(InvalidModelError, match='species'):
        build_model('batoid', {'species': 'manta'})
    with pytest.raises(InvalidModelError, match='simple_rows'):
        build_model('batoid', {**SMALL, 'simple_rows': -1})
    with pytest.raises(InvalidModelError, match='reduction'):
        build_model('batoid', {'reduction': 'half'})
    with pytest.raises(InvalidModelError, match='unknown batoid parameter'):
        build_model('batoid', {'wingspan': 1.0})


def test_body_mass_override_scales_the_thickness_plate_inertia():
    base = build_model('batoid', SMALL).info['body']
    heavy = build_model('batoid', {**SMALL, 'body_mass': 2 * base['mass']}).info['body']
    np.testing.assert_allclose(heavy['inertia'], 2 * np.array(base['inertia']), rtol=1e-12)
    given = build_model('batoid', {**SMALL, 'body_inertia': [1e-4, 2e-4, 3e-4]}).info['body']
    assert given['inertia'] == [1e-4, 2e-4, 3e-4] and given['source'] == 'given'


def test_printed_xy_ratios_equal_the_local_frame_on_rectangular_grids():
    """
    Check that the printed x/y ratios equal the local frame on rectangular grids.

    curvature_frame='xy' (zero denominators dropped) is the default 'local' frame there; on
    a radial grid the printed ratios blow up.
    """
    local = build_model('batoid', {'species': 'butterfly', 'reduction': 'symmetric'})
    xy = build_model('batoid', {'species': 'butterfly', 'reduction': 'symmetric',
                                'curvature_frame': 'xy'})
    for key in ('K', 'D'):
        np.testing.assert_allclose(getattr(xy.bilinear, key), getattr(local.bilinear, key),
                                   rtol=1e-12, atol=1e-12 * np.abs(local.bilinear.K).max())
    np.testing.assert_allclose(xy.extras['T_c'], local.extras['T_c'], rtol=1e-12, atol=1e-6)
    rad = {'species': 'atlantic', 'grid': 'radial', 'reduction': 'symmetric'}
    k_local = np.abs(build_model('batoid', rad).bilinear.K).max()
    k_xy = np.abs(build_model('batoid', {**rad, 'curvature_frame': 'xy'}).bilinear.K).max()
    assert k_xy > 1e4 * k_local     # rows at 1.57 rad: dx = 8 um between joints


def test_radial_stiffness_is_calibrated_by_the_bending_test():
    """
    Section 4.1.3 fits both grids to one bending test of an Atlantic ray.

    With our curvature the recalibrated radial value gives the rectangular grid's tip
    stiffness (to the 4 digits stored); with the printed x/y ratios the reference's radial
    value 9.2e-7 t comes within 25 % of it too, while in our frame it would be 35x softer.
    """
    from rectifier_ros.models.batoid import analyses as an
    rect = an.bending_test(build_model('batoid', {'species': 'atlantic'}))[0]
    local = an.bending_test(build_model('batoid', {'species': 'atlantic', 'grid': 'radial'}))[0]
    assert local == pytest.approx(rect, rel=1e-3)
    xy = an.bending_test(build_model('batoid', {'species': 'atlantic', 'grid': 'radial',
                                                'curvature_frame': 'xy'}))[0]
    assert 0.75 * rect < xy < rect
    literal = an.bending_test(build_model('batoid', {'species': 'atlantic', 'grid': 'radial',
                                                     'stiffness_coefficient': 9.2e-7}))[0]
    assert literal < rect / 30
