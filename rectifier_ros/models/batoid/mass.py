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
Thickness (Table 4.3), point masses and the main body's mass and inertia.

The reference gives ``m_i = rho d^2 t(x_p, y_p)`` but not the main body's
mass or inertia.  Our choice (docs/batoid.md): the body is the box
``|x| <= w_b/2`` by ``l_b`` centred on the grid rows, with the same fitted
thickness t(x, y) and density; its mass, centre of mass and principal
inertia are integrated numerically (midpoint rule, 40 x 200 cells).
"""

from dataclasses import dataclass

import numpy as np

from . import data
from ...core.errors import InvalidModelError


@dataclass(frozen=True)
class Thickness:
    """t(x, y) = axx x^2 + axy x y + ayy y^2 + ax x + ay y + a, with x -> |x| (m)."""

    coefficients: tuple

    def __call__(self, x, y):
        """Return the thickness at body-frame (x, y) in metres (mirror-symmetric in x)."""
        axx, axy, ayy, ax, ay, a = self.coefficients
        x = np.abs(np.asarray(x, dtype=float))
        y = np.asarray(y, dtype=float)
        return axx * x * x + axy * x * y + ayy * y * y + ax * x + ay * y + a


def thickness_for(species, uniform=None):
    """Return the fitted thickness of a species, or a uniform one (simple wings)."""
    if uniform is not None:
        return Thickness((0.0, 0.0, 0.0, 0.0, 0.0, float(uniform)))
    return Thickness(data.THICKNESS[species])


def point_masses(thickness, points, rho, spacing):
    """``m_i = rho d^2 t(x_p, y_p)`` (section 4.1.3); raises if t <= 0 anywhere."""
    t = thickness(points[:, 0], points[:, 1])
    if np.any(t <= 0):
        k = int(np.argmin(t))
        raise InvalidModelError(
            f'thickness fit t(x, y) is {t[k]:.3g} m (not positive) at the point mass '
            f'({points[k, 0]:.3f}, {points[k, 1]:.3f}) m')
    return rho * spacing ** 2 * t, t


@dataclass(frozen=True)
class Body:
    """Main body: mass, centre of mass (x = 0, y) in grid coordinates, inertia diag."""

    mass: float
    y: float
    inertia: tuple       # (J_x, J_y, J_z) about the body's centre of mass
    source: str


def body_from_thickness(thickness, rho, width, length, y_centre, cells=(40, 200)):
    """Integrate a plate of thickness t(x, y) over the body box (midpoint rule)."""
    nx, ny = cells
    hx, hy = width / nx, length / ny
    xs = -0.5 * width + (np.arange(nx) + 0.5) * hx
    ys = y_centre - 0.5 * length + (np.arange(ny) + 0.5) * hy
    X, Y = np.meshgrid(xs, ys, indexing='ij')
    t = thickness(X, Y)
    if np.any(t <= 0):
        raise InvalidModelError(
            f'thickness fit is not positive over the main body (min {t.min():.3g} m)')
    dm = rho * t * hx * hy
    mass = float(dm.sum())
    yc = float((dm * Y).sum() / mass)
    dy = Y - yc
    jx = float((dm * (dy ** 2 + t ** 2 / 12)).sum())
    jy = float((dm * (X ** 2 + t ** 2 / 12)).sum())
    jz = float((dm * (X ** 2 + dy ** 2)).sum())
    return Body(mass, yc, (jx, jy, jz), 'thickness')
