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
Body-fixed wing grids (section 4.1.1, Tables 4.1 and 4.2, Fig. 4.7).

A wing is a set of rows; row i starts at the body joint ``r_{i,0}`` and has
joints ``r_{i,j}``, j = 1..n_{r_i}, spaced d along the row direction.  The
point mass (i, j) sits half way between joints (i, j-1) and (i, j).  Joints
and point masses share one index (row-major, head row first), so a wing has
as many point masses as joints.  The left wing is the mirror image x -> -x.
"""

from dataclasses import dataclass

import numpy as np

from . import data
from ...core.errors import InvalidModelError

GRIDS = ('rect', 'radial', 'radial_shifted', 'simple')
WINGS = ('left', 'right')


@dataclass(frozen=True, eq=False)
class Wing:
    """One wing on the body-fixed grid (all arrays indexed by joint/point)."""

    side: str                 # 'left' | 'right'
    row: np.ndarray           # (N,) row index i, 0-based from the head
    col: np.ndarray           # (N,) column index j, 1-based from the body
    joints: np.ndarray        # (N, 2) joint positions (x, y)
    roots: np.ndarray         # (rows, 2) body joints r_{i,0}
    points: np.ndarray        # (N, 2) point-mass positions
    prev: np.ndarray          # (N,) index of joint (i, j-1), -1 for the root
    up: np.ndarray            # (N,) index of (i-1, j), -1 if absent
    down: np.ndarray          # (N,) index of (i+1, j), -1 if absent

    @property
    def size(self):
        """Return the number of joints (= point masses) on the wing."""
        return self.row.size

    @property
    def n_rows(self):
        """Return the number of rows."""
        return self.roots.shape[0]

    def names(self):
        """Return joint names ``<side>_rRR_cCC`` (rows from the head, columns from the body)."""
        return [f'{self.side}_r{i + 1:02d}_c{j:02d}' for i, j in zip(self.row, self.col)]

    def edge(self):
        """Return indices of the last joint of each row, head to tail (the wing's outer edge)."""
        last = {}
        for k, i in enumerate(self.row):
            last[int(i)] = k
        return np.array([last[i] for i in sorted(last)], dtype=int)

    def tip(self, tol=None):
        """
        Return indices of the outermost joints (largest distance |x| from the midline).

        Every row end within ``tol`` (default d/2) of the largest |x| counts.
        """
        edge = self.edge()
        reach = np.abs(self.joints[edge, 0])
        tol = 0.5 * data.SPACING if tol is None else tol
        return edge[reach >= reach.max() - tol]


@dataclass(frozen=True, eq=False)
class BatoidGrid:
    """Both wings; shape variables are ordered [left wing, right wing]."""

    name: str
    kind: str
    left: Wing
    right: Wing
    spacing: float

    @property
    def wings(self):
        """Return the two wings, left first."""
        return (self.left, self.right)

    @property
    def n_points(self):
        """Total number of joints n_p (both wings)."""
        return self.left.size + self.right.size

    def offsets(self):
        """Start index of each wing in z = [left, right]."""
        return (0, self.left.size)

    def joints(self):
        """(n_p, 2) joint positions, left wing first."""
        return np.vstack((self.left.joints, self.right.joints))

    def points(self):
        """(n_p, 2) point-mass positions, left wing first."""
        return np.vstack((self.left.points, self.right.points))

    def names(self):
        """Joint (and actuator) names, left wing first."""
        return self.left.names() + self.right.names()

    def y_range(self):
        """(y_min, y_max) over the body joints of the rows."""
        ys = self.right.roots[:, 1]
        return float(ys.min()), float(ys.max())


def _wing(side, rows, spacing, stagger=0.0):
    """
    Build a wing from rows (y0, x0, count, angle); mirror x for the left wing.

    ``stagger`` shifts the joints of row k toward the body by frac(k*stagger)*d
    (only the first segment gets shorter), the shifted radial grid.
    """
    sign = 1.0 if side == 'right' else -1.0
    row, col, joints, points, roots = [], [], [], [], []
    for k, (y0, x0, count, angle) in enumerate(rows):
        if count < 1:
            raise InvalidModelError(f'grid row {k + 1} must have at least one point mass')
        direction = np.array([np.cos(angle), np.sin(angle)])
        root = np.array([x0, y0])
        shift = (k * stagger) % 1.0
        radii = (np.arange(1, count + 1) - shift) * spacing
        pos = root + radii[:, None] * direction
        prev_pos = np.vstack((root, pos[:-1]))
        roots.append(root)
        for j in range(count):
            row.append(k)
            col.append(j + 1)
            joints.append(pos[j])
            points.append(0.5 * (pos[j] + prev_pos[j]))
    joints = np.array(joints)
    points = np.array(points)
    roots = np.array(roots)
    joints[:, 0] *= sign
    points[:, 0] *= sign
    roots[:, 0] *= sign
    row = np.array(row)
    col = np.array(col)
    index = {(int(i), int(j)): k for k, (i, j) in enumerate(zip(row, col))}

    def look(di, dj):
        return np.array([index.get((int(i) + di, int(j) + dj), -1)
                         for i, j in zip(row, col)], dtype=int)

    return Wing(side=side, row=row, col=col, joints=joints, roots=roots, points=points,
                prev=look(0, -1), up=look(-1, 0), down=look(1, 0))


def _make(name, kind, rows, spacing, stagger=0.0):
    return BatoidGrid(name=name, kind=kind,
                      left=_wing('left', rows, spacing, stagger),
                      right=_wing('right', rows, spacing, stagger), spacing=spacing)


def species_grid(species, kind, stagger=0.5):
    """
    Grid of a batoid: ``kind`` 'rect' (Table 4.1), 'radial' (Table 4.2) or 'radial_shifted'.

    The shifted radial grid (Cownose only in the reference) staggers the joints
    of successive rows by ``stagger`` d (see docs/batoid.md).
    """
    if species not in data.SPECIES:
        raise InvalidModelError(
            f'species must be one of {", ".join(data.SPECIES)}, got {species!r}')
    if kind == 'rect':
        return _make(f'{species}_rect', kind, data.rect_rows(species), data.SPACING)
    if kind in ('radial', 'radial_shifted'):
        if species not in data._RADIAL:
            raise InvalidModelError(
                f'grid {kind!r} is tabulated (Table 4.2) only for '
                f'{", ".join(sorted(data._RADIAL))}, not {species!r}')
        st = stagger if kind == 'radial_shifted' else 0.0
        return _make(f'{species}_{kind}', kind, data.radial_rows(species), data.SPACING, st)
    raise InvalidModelError(f'grid must be one of {", ".join(GRIDS)}, got {kind!r}')


def simple_grid(n_rows, n_cols, root_x=data.BODY_WIDTH / 2, spacing=data.SPACING):
    """
    Rectangular wing of ``n_rows`` x ``n_cols`` point masses (section 4.2.2).

    The wing joins the body along x = root_x; rows are centred on y = 0.
    """
    if int(n_rows) < 1 or int(n_cols) < 1:
        raise InvalidModelError(
            f'simple wing needs at least 1 row and 1 column, got {n_rows} x {n_cols}')
    n_rows, n_cols = int(n_rows), int(n_cols)
    ys = (0.5 * (n_rows - 1) - np.arange(n_rows)) * spacing
    rows = [(float(y), root_x, n_cols, 0.0) for y in ys]
    return _make(f'simple_{n_rows}x{n_cols}', 'simple', rows, spacing)
