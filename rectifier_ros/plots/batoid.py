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
* :func:`mode_shapes` -- undamped natural modes (Figs. 6.4-6.9);
* :func:`comparison_figures` -- the three comparison figures of one ray drawn
  from :func:`rectifier_ros.models.batoid.figure_data.figure_set`
  (``rectifier-gait figures``): :func:`normalized_cost_figure`,
  :func:`optimal_contours_figure`, :func:`gait_comparison_figure`.

Wing coordinates are in cm; the phase is in cycles (2 pi rad), as in Fig. 4.16.
"""

import heapq
from pathlib import Path

from matplotlib.ticker import MaxNLocator
from matplotlib.tri import Triangulation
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
    """
    Phases of ``z`` unwrapped over the grid graph, larger amplitudes first (rad).

    Starting from the joint of largest amplitude, each joint takes the phase
    of an unwrapped neighbour plus their wrapped difference, joining the
    pairs of largest amplitude first (``min(|z_a|, |z_b|)``), so that the
    unavoidable jumps of a phase vortex fall where the amplitude is small.
    """
    z = np.asarray(z, dtype=complex)
    raw = np.angle(z)
    mag = np.abs(z)
    out = np.full(z.size, np.nan)
    nb = _neighbours(wing)
    for start in np.argsort(-mag, kind='stable'):
        if np.isfinite(out[start]):
            continue
        out[start] = raw[start]
        heap = [(-min(mag[start], mag[o]), int(start), int(o)) for o in nb[start]]
        heapq.heapify(heap)
        while heap:
            _, k, o = heapq.heappop(heap)
            if np.isfinite(out[o]):
                continue
            out[o] = out[k] + np.angle(np.exp(1j * (raw[o] - out[k])))
            for q in nb[o]:
                if not np.isfinite(out[q]):
                    heapq.heappush(heap, (-min(mag[o], mag[q]), o, int(q)))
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


# -- comparison figures (data of models.batoid.figure_data) ---------------------------------------
#: Resolution of the comparison figures (small PNGs for the documentation).
COMPARISON_DPI = 80

#: Palette size of the comparison figures' PNGs.
COMPARISON_COLORS = 128

#: Width of one wing panel (inches, without its colour bar).
PANEL_WIDTH = 2.3


def normalized_cost_figure(curves, title='', observed_frequency=None):
    """
    Minimum cost of every objective over its minimum against omega, on one log-log plot.

    ``curves`` is :func:`figure_data.normalized_cost_curves`; each objective
    is one line (``gid`` = the objective, infeasible points left out) and its
    smallest point is ringed.  Returns the figure.
    """
    omega = np.asarray(curves['omega'], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for obj, cost in curves['curves'].items():
        cost = np.asarray(cost, dtype=float)
        ok = np.isfinite(cost)
        if not ok.any():
            continue
        line, = ax.loglog(omega[ok], cost[ok], '-', marker='.', ms=4, gid=obj,
                          label=obj.replace('_', ' '))
        best = curves['minimum'][obj]['omega']
        ax.plot([best], [1.0], 'o', ms=8, mfc='none', color=line.get_color())
    if observed_frequency:
        ax.axvline(observed_frequency, color='k', ls='--', lw=0.8,
                   label=f'observed {observed_frequency:g} rad/s')
    ax.set_xlabel(r'$\omega$ [rad/s]')
    ax.set_ylabel('minimum cost / its smallest value')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or 'cost against frequency')
    return fig


def _triangulation(x, y):
    """Delaunay triangles of the joints, without those bridging a notch of the grid."""
    tri = Triangulation(x, y)
    pts = np.column_stack((x, y))
    dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    np.fill_diagonal(dist, np.inf)
    reach = 2.0 * dist.min(axis=1).max()
    corners = pts[tri.triangles]
    longest = np.max([np.linalg.norm(corners[:, k] - corners[:, k - 1], axis=1)
                      for k in range(3)], axis=0)
    if np.any(longest <= reach):
        tri.set_mask(longest > reach)
    return tri


def display_phase(wing, contours):
    """
    Phase of a :func:`figure_data.wing_contours` field unwrapped over the grid (cycles).

    Equal to ``contours['phase']`` up to whole cycles at every joint, and to
    it at the joint of largest amplitude.
    """
    amplitude = np.asarray(contours['amplitude'], dtype=float)
    z = amplitude * np.exp(2j * np.pi * np.asarray(contours['phase'], dtype=float))
    return unwrap_on_grid(wing, z) / (2.0 * np.pi)


def _field(fig, ax, contours, values, cmap, label):
    x, y = 100.0 * np.asarray(contours['x']), 100.0 * np.asarray(contours['y'])
    lo, hi = float(np.min(values)), float(np.max(values))
    hi = max(hi, lo + 1e-9 * max(1.0, abs(lo)))
    levels = MaxNLocator(nbins=10).tick_values(lo, hi)
    cs = ax.tricontourf(_triangulation(x, y), values, levels=levels, cmap=cmap)
    ax.scatter(x, y, s=2, c='k', linewidths=0)
    bar = fig.colorbar(cs, ax=ax, shrink=0.9, ticks=MaxNLocator(5))
    bar.set_label(label, fontsize=8)
    bar.ax.tick_params(labelsize=7)
    ax.set_aspect('equal')
    ax.tick_params(labelsize=7)


def _panel_grid(wing, columns):
    """Figure with 2 rows (amplitude, phase) x ``columns`` wing panels."""
    span = np.ptp(wing.joints[:, 0]) or 1.0
    chord = np.ptp(wing.joints[:, 1]) or 1.0
    height = float(np.clip(PANEL_WIDTH * chord / span, 1.2, 3.6))
    width = min(PANEL_WIDTH, height * span / chord)
    fig, axes = plt.subplots(2, columns, figsize=((width + 1.2) * columns, 2 * height + 1.1),
                             squeeze=False, sharex=True, sharey=True)
    axes[0, 0].xaxis.set_major_locator(MaxNLocator(4))
    axes[0, 0].yaxis.set_major_locator(MaxNLocator(5))
    for ax in axes[1]:
        ax.set_xlabel('x [cm] (span)', fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel('y [cm] (head up)', fontsize=8)
    return fig, axes


def _gait_panels(fig, column, wing, contours):
    _field(fig, column[0], contours, 100.0 * np.asarray(contours['amplitude']), 'viridis',
           'amplitude [cm]')
    _field(fig, column[1], contours, display_phase(wing, contours), 'plasma',
           'phase [cycles]')


def _no_gait(column, heading, status):
    column[0].set_title(heading, fontsize=8)
    column[0].text(0.5, 0.5, f'no gait ({status})', ha='center', va='center',
                   transform=column[0].transAxes)
    for ax in column:
        ax.set_xticks([])
        ax.set_yticks([])


def _gait_title(heading, frequency, tip, lag, note=''):
    when = 'shape independent of $\\omega$' if frequency is None else f'{frequency:.3g} rad/s'
    return (f'{heading}\n{when}' + (f' ({note})' if note else '')
            + f'\ntip {100.0 * tip:.1f} cm, lag {lag:.2f} rad')


def _note(metrics):
    notes = []
    if metrics.get('status', 'ok') != 'ok':
        notes.append(metrics['status'])
    if metrics.get('beta', 1.0) < 1.0:
        notes.append('tip bound active')
    return ', '.join(notes)


def optimal_contours_figure(wing, optimal, title=''):
    """
    Amplitude (top, cm) and phase (bottom, cycles) of the optimal gait of each objective.

    ``optimal`` is :func:`figure_data.optimal_contours`, ``wing`` the right
    wing of the grid; one column per objective, head up, span to the right.
    Returns the figure.
    """
    fig, axes = _panel_grid(wing, len(optimal))
    for column, (obj, entry) in zip(axes.T, optimal.items()):
        heading = f'min {obj.replace("_", " ")}'
        if 'contours' not in entry:
            _no_gait(column, heading, entry.get('status'))
            continue
        met = entry['metrics']
        _gait_panels(fig, column, wing, entry['contours'])
        column[0].set_title(_gait_title(heading, met['frequency'], met['tip_amplitude'],
                                        met['phase_lag'], _note(met)), fontsize=8)
    fig.suptitle(title or 'optimal gaits: amplitude (top) and phase (bottom)')
    return fig


COMPARISON_HEADINGS = {'optimal': 'optimal: min {objective}',
                       'basic': 'basic gait (2.8) at the observed tip',
                       'observed': 'observed gait (Table 4.4)'}


def gait_comparison_figure(wing, comparison, title=''):
    """
    Optimal, basic and observed gaits side by side: amplitude (top, cm), phase (bottom).

    ``comparison`` is :func:`figure_data.gait_comparison` (no observed
    column for a grid without an observed gait).  The basic gait's shape
    does not depend on omega (its thrust is linear in omega, its curvature
    measure independent of it), so no frequency is shown for it.  Returns the
    figure.
    """
    kinds = [k for k in ('optimal', 'basic', 'observed') if k in comparison]
    fig, axes = _panel_grid(wing, len(kinds))
    for column, kind in zip(axes.T, kinds):
        entry = comparison[kind]
        heading = COMPARISON_HEADINGS[kind].format(
            objective=str(entry.get('objective', '')).replace('_', ' '))
        if 'contours' not in entry:
            _no_gait(column, heading, entry.get('status'))
            continue
        _gait_panels(fig, column, wing, entry['contours'])
        frequency = None if kind == 'basic' else entry['frequency']
        column[0].set_title(_gait_title(heading, frequency, entry['tip_amplitude'],
                                        entry['phase_lag'], _note(entry)), fontsize=8)
    fig.suptitle(title or 'optimal, basic and observed gaits')
    return fig


def comparison_figures(bundle, data, out, name, dpi=COMPARISON_DPI, colors=COMPARISON_COLORS):
    """
    Write the three comparison figures of :func:`figure_data.figure_set` data to ``out``.

    Files ``<name>_cost_curves.png``, ``<name>_optimal_contours.png`` and
    ``<name>_gait_comparison.png``; returns their paths in that order.
    """
    out = Path(out)
    wing = bundle.extras['grid'].right
    obs = bundle.info.get('observed')
    figures = (
        ('cost_curves', normalized_cost_figure(
            data['cost_curves'], f'{name}: minimum cost of each objective, normalized',
            obs['frequency'] if obs else None)),
        ('optimal_contours', optimal_contours_figure(
            wing, data['optimal'], f'{name}: optimal gaits, right wing, amplitude (top) and '
            'phase (bottom)')),
        ('gait_comparison', gait_comparison_figure(
            wing, data['comparison'], f'{name}: optimal, basic and observed gaits')),
    )
    return [save(fig, out / f'{name}_{tag}.png', dpi=dpi, colors=colors) for tag, fig in figures]
