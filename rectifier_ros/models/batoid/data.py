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
Reference data of chapter 4 (section 4.1.3, Tables 4.1-4.4).

Lengths in metres unless the name says otherwise.  Rows run from head
(largest y) to tail; the tables describe the right wing (x > 0).
"""

SPECIES = ('atlantic', 'butterfly', 'cownose')

#: Grid spacing d (section 4.1.3).
SPACING = 0.01
#: Starting x of every rectangular row, x_{i,0} = 3 cm (Table 4.1 caption text).
RECT_ROOT_X = 0.03

#: Table 4.1: row y_{i,0} [mm] -> point-mass count n_{r_i}.
_RECT_Y_MM = (90, 80, 70, 60, 50, 40, 30, 20, 10, 0, -10, -20, -30, -40, -50, -60,
              -70, -80, -90, -100, -110)
_RECT_COUNTS = {
    'atlantic': (1, 2, 4, 5, 6, 7, 7, 7, 7, 6, 6, 6, 6, 5, 5, 5, 4, 4, 3, 2, 1),
    'butterfly': (None, None, None, 1, 2, 3, 4, 6, 9, 10, 10, 10, 9, 8, 7, 5, 3, 1,
                  None, None, None),
    'cownose': (None, None, None, 1, 3, 4, 6, 7, 8, 11, 12, 13, 13, 8, 6, 5, 4, 3, 2,
                None, None),
}

#: Table 4.2: y_{i,0} [mm], x_{i,0} [mm], n_{r_i}, row angle [rad].
_RADIAL = {
    'atlantic': (
        (90, 10, 2, 1.57), (80, 20, 2, 1.57), (70, 30, 3, 1.33), (60, 35, 3, 1.11),
        (50, 40, 4, 0.79), (40, 40, 5, 0.46), (30, 40, 6, 0.38), (20, 40, 6, 0.32),
        (10, 40, 7, 0.32), (0, 35, 7, 0.24), (-10, 35, 7, 0.14), (-20, 35, 6, 0.00),
        (-30, 35, 5, -0.10), (-40, 40, 4, -0.24), (-50, 40, 4, -0.46),
        (-60, 40, 3, -0.59), (-70, 40, 3, -0.79), (-80, 40, 2, -1.11),
        (-90, 40, 2, -1.25), (-100, 35, 1, -1.33)),
    'cownose': (
        (60, 40, 1, 0.79), (50, 41, 2, 0.00), (40, 42, 3, 0.11), (30, 42, 4, 0.20),
        (20, 40, 6, 0.17), (10, 35, 7, 0.12), (0, 32, 11, 0.00), (-10, 30, 13, -0.07),
        (-20, 33, 13, -0.07), (-30, 35, 11, -0.03), (-40, 36, 7, 0.00),
        (-50, 38, 6, 0.00), (-60, 40, 3, -0.17), (-70, 38, 2, -0.59),
        (-80, 33, 1, -1.25)),
}

#: Table 4.3: t(x, y) = axx x^2 + axy x y + ayy y^2 + ax x + ay y + a  [m].
THICKNESS = {
    'atlantic': (2.5524, 0.1753, -1.3138, -0.5488, -0.0231, 0.0348),
    'butterfly': (0.3345, -0.1943, -1.8787, -0.1591, -0.0101, 0.0167),
    'cownose': (1.7524, 0.2228, -3.9812, -0.5528, -0.0971, 0.0467),
}

#: Main-body length l_b (section 4.1.3).
BODY_LENGTH = {'atlantic': 0.2, 'butterfly': 0.15, 'cownose': 0.15}
#: Main-body width w_b.
BODY_WIDTH = 0.06

#: Wing stiffness of the bending tests (section 4.1.3, "Wing stiffness"):
#: uniform k [N/m] and thickness-proportional k = coef * t(x, y).
STIFFNESS = {
    'rect': {'uniform': 2.2e-7, 'thickness': 2.6e-5},
    'radial': {'uniform': 9.0e-9, 'thickness': 9.2e-7},
}
#: Radial-grid values for our rotation-invariant curvature (curvature_frame 'local'):
#: the reference's radial values were fitted with its printed x/y ratios, which are
#: 30x stiffer on the radial rows.  These make the simulated bending test of the Atlantic
#: radial grid (unit tip load, clamped root) match the rectangular grid with the
#: reference's rectangular value, as both matched the same ray (analyses.bending_test).
STIFFNESS_RADIAL_LOCAL = {'uniform': 2.489e-7, 'thickness': 3.19e-5}

#: Fluid (section 4.1.3): density, viscosity, normal-velocity operating range.
RHO = 1000.0
MU = 1e-3
V_Z = 0.4

#: Table 4.4: observed gaits (omega [rad/s], tip amplitude [m], phase lag [rad]).
OBSERVED = {
    'atlantic': (15.7, 0.03, 8.0),
    'butterfly': (8.38, 0.05, 3.8),
    'cownose': (7.85, 0.09, 2.5),
}


def rect_rows(species):
    """Rows of the rectangular grid: list of (y0, x0, count, angle=0)."""
    rows = []
    for y_mm, count in zip(_RECT_Y_MM, _RECT_COUNTS[species]):
        if count:
            rows.append((y_mm * 1e-3, RECT_ROOT_X, count, 0.0))
    return rows


def radial_rows(species):
    """Rows of the radial grid (Table 4.2): list of (y0, x0, count, angle)."""
    return [(y * 1e-3, x * 1e-3, n, a) for y, x, n, a in _RADIAL[species]]
