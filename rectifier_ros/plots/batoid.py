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
Batoid figures (matplotlib, Agg; no ROS).  Each function writes one PNG, returns its path.

* :func:`wing_contours` -- amplitude and phase contours over the wings (Figs. 4.16/4.18/4.24);
* :func:`gait_snapshots` -- the wings in the body frame at t = 0, T/4, T/2, 3T/4 (Fig. 4.12);
* :func:`cost_vs_frequency` -- minimum cost of each objective against omega (Fig. 6.16);
* :func:`mode_shapes` -- undamped natural modes (Figs. 6.4-6.9).

Wing coordinates are in cm; the phase is in cycles (2 pi rad), as in Fig. 4.16.
"""

from collections import deque

import numpy as np

from .figure import plt, save
from ..core.solver import cost_curve, solve_optimal_gait
from ..models.batoid import analyses

OBJECTIVE_UNITS = {'curvature': 'm$^{-2}$', 'curvature_rate': 'm$^{-2}$ s$^{-2}$',
                   'power': 'W', 'actuation': 'N$^2$', 'actuation_rate': 'N$^2$ s$^{-2}$'}


def _neighbours(wing):
    nb = [[] for _ in range(wing.size)]
    for k in range(wing.size):
        for o in (wing.prev[k], wing.up[k], wing.down[k]):
            if o >= 0:
                nb[k].append(int(o))
                nb[int(o)].append(k)
    return nb


def unwrap_on_grid(wing, z):
    """Phases of ``z`` unwrapped over the grid graph from the largest amplitude (rad)."""
    z = np.asarray(z, dtype=complex)
    raw = np.angle(z)
    out = np.full(z.size, np.nan)
    nb = _neighbours(wing)
    for start in np.argsort(-np.abs(z)):
        if np.isfinite(out[start]):
            continue
        out[start] = raw[start]
        queue = deque([int(start)])
        while queue:
            k = queue.popleft()
            for o in sorted(nb[k], key=lambda i: -abs(z[i])):
                if not np.isfinite(out[o]):
                    out[o] = out[k] + np.angle(np.exp(1j * (raw[o] - out[k])))
                    queue.append(o)
    return out


def _wing_field(ax, wing, values, levels, cmap):
    xy = wing.joints * 100
    pts = np.vstack((xy, wing.roots * 100))
    vals = np.concatenate((values, np.full(wing.n_rows, np.nan)))
    ok = np.isfinite(vals)
    if ok.sum() >= 3:
        try:
            return ax.tricontourf(pts[ok, 0], pts[ok, 1], vals[ok], levels=levels, cmap=cmap)
        except (ValueError, RuntimeError):
            pass
    return ax.scatter(xy[:, 0], xy[:, 1], c=values, cmap=cmap, s=25)


def wing_contours(bundle, theta_hat, path, title=''):
    """Amplitude (top, cm) and phase (bottom, cycles) contours over both wings."""
    grid = bundle.extras['grid']
    zl, zr = analyses.wing_heights(bundle, theta_hat)
    amp = [np.abs(zl) * 100, np.abs(zr) * 100]
    ph = [unwrap_on_grid(w, z) / (2 * np.pi) for w, z in zip(grid.wings, (zl, zr))]
    ref = ph[1][grid.right.tip()].mean()
    ph = [p - ref for p in ph]
    fig, axes = plt.subplots(2, 1, figsize=(6.0, 7.0), sharex=True)
    amax = max(a.max() for a in amp) or 1.0
    alev = np.linspace(0, amax, 13)
    lo = min(np.nanmin(p) for p in ph)
    hi = max(np.nanmax(p) for p in ph)
    plev = np.linspace(lo, hi + 1e-9 * max(1.0, abs(hi)), 13)
    for w, a, p in zip(grid.wings, amp, ph):
        ca = _wing_field(axes[0], w, a, alev, 'viridis')
        cp = _wing_field(axes[1], w, p, plev, 'twilight_shifted')
    fig.colorbar(ca, ax=axes[0], label='amplitude [cm]')
    fig.colorbar(cp, ax=axes[1], label='phase [cycles]')
    for ax in axes:
        _body_outline(ax, bundle)
        ax.set_aspect('equal')
        ax.set_ylabel('y [cm] (swimming direction)')
    axes[1].set_xlabel('x [cm]')
    axes[0].set_title(title or 'wing amplitude and phase')
    return save(fig, path)


def _body_outline(ax, bundle):
    b = bundle.info['body']
    w, L, yc = b['width'] * 100, b['length'] * 100, 0.0
    y0, y1 = bundle.extras['grid'].y_range()
    yc = 50 * (y0 + y1)
    ax.plot([-w / 2, w / 2, w / 2, -w / 2, -w / 2],
            [yc - L / 2, yc - L / 2, yc + L / 2, yc + L / 2, yc - L / 2], 'k-', lw=0.8)


def gait_snapshots(bundle, gait, path, count=4, title=''):
    """Wing surfaces in the body frame at t = k T / count (k = 0..count-1), in cm."""
    grid = bundle.extras['grid']
    zl, zr = analyses.wing_heights(bundle, gait.theta_hat)
    zmax = max(np.abs(zl).max(), np.abs(zr).max()) * 100 or 1.0
    fig = plt.figure(figsize=(4.0 * count, 3.8))
    for k in range(count):
        ax = fig.add_subplot(1, count, k + 1, projection='3d')
        rot = np.exp(2j * np.pi * k / count)
        for w, z in zip(grid.wings, (zl, zr)):
            xy = np.vstack((w.joints, w.roots)) * 100
            h = np.concatenate(((z * rot).real, np.zeros(w.n_rows))) * 100
            try:
                ax.plot_trisurf(xy[:, 0], xy[:, 1], h, cmap='coolwarm', vmin=-zmax,
                                vmax=zmax, linewidth=0.1, edgecolor='k', alpha=0.9)
            except (ValueError, RuntimeError):
                ax.scatter(xy[:, 0], xy[:, 1], h, c=h, cmap='coolwarm', s=8)
        ax.set_zlim(-zmax, zmax)
        ax.set_title(f't = {k}T/{count}')
        ax.set_xlabel('x [cm]')
        ax.set_ylabel('y [cm]')
        ax.view_init(elev=22, azim=-80)
    fig.suptitle(title or f'gait at {gait.omega:.3g} rad/s (body frame, z in cm)')
    return save(fig, path)


def cost_vs_frequency(bundle, path, objectives=analyses.OBJECTIVES, omega=None, speed=None):
    """Minimum cost of each objective against omega, global optimum marked (Fig. 6.16)."""
    model = bundle.bilinear
    speed = bundle.info['speed_nominal'] if speed is None else speed
    omega = np.geomspace(0.5, 200.0, 60) if omega is None else np.asarray(omega, float)
    fig, axes = plt.subplots(1, len(objectives), figsize=(3.6 * len(objectives), 3.3),
                             squeeze=False)
    for ax, name in zip(axes[0], objectives):
        cost, _ = cost_curve(model, name, speed, omega)
        ok = np.isfinite(cost) & (cost > 0)
        ax.loglog(omega[ok], cost[ok], 'b-')
        res = solve_optimal_gait(model, name, speed,
                                 frequency_range=(float(omega[0]), float(omega[-1])))
        if res.gait is not None:
            mark = 'o' if res.status == 'ok' else 's'
            ax.plot([res.gait.omega], [res.gait.cost], mark, color='k')
            ax.annotate(f'{res.gait.omega:.3g} rad/s ({res.status})',
                        (res.gait.omega, res.gait.cost), textcoords='offset points',
                        xytext=(4, 8), fontsize=8)
        obs = bundle.info.get('observed')
        if obs:
            ax.axvline(obs['frequency'], color='g', lw=0.8, ls='--')
        ax.set_xlabel(r'$\omega$ [rad/s]')
        ax.set_ylabel(f'{name} [{OBJECTIVE_UNITS.get(name, "SI")}]')
        ax.set_title(name.replace('_', ' '))
        ax.grid(True, which='both', alpha=0.3)
    fig.tight_layout()
    return save(fig, path)


def mode_shapes(bundle, path, count=10):
    """Undamped natural modes: signed wing deflection of each mode, frequency in the title."""
    grid = bundle.extras['grid']
    listing, nm = analyses.modes(bundle, count)
    cols = min(5, len(listing))
    rows = int(np.ceil(len(listing) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.0 * rows), squeeze=False)
    for k, (ax, mode) in enumerate(zip(axes.flat, listing)):
        zl, zr = analyses.wing_heights(bundle, nm.shapes[:, k])
        scale = max(np.abs(zl).max(), np.abs(zr).max()) or 1.0
        lev = np.linspace(-1, 1, 11)
        for w, z in zip(grid.wings, (zl, zr)):
            _wing_field(ax, w, z.real / scale, lev, 'coolwarm')
        _body_outline(ax, bundle)
        ax.set_aspect('equal')
        ax.set_title(f'{k + 1}: {mode["frequency"]:.3g} rad/s\n{mode["symmetry"]}', fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in list(axes.flat)[len(listing):]:
        ax.axis('off')
    fig.tight_layout()
    return save(fig, path)
