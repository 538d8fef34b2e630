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
Figures of plans and simulations of any model family (matplotlib, Agg; no ROS).

Each function writes one PNG and returns its path:

* :func:`cost_vs_frequency` -- minimum cost per objective against omega (Fig. 3.4);
* :func:`amplitude_phase` -- amplitude and phase of the actuator displacements
  along the body (Figs. 3.6/3.7);
* :func:`body_snapshots` -- the body over one cycle (Figs. 3.5/3.8), for plants
  with ``link_positions``;
* :func:`speed_over_time` -- centre-of-mass velocity of a simulation (Fig. 3.9).
"""

import math
import os
from pathlib import Path

import numpy as np

from .figure import plt, save
from ..core.solver import cost_curve, solve_optimal_gait

#: Objectives compared on the cost-vs-frequency figure, with display units.
STANDARD_OBJECTIVES = (('power', 1e3, 'mW'), ('torque', 1e10, '(N mm 100)$^2$'),
                       ('shape_rate', (180 / math.pi / 1e3) ** 2, '(deg/ms)$^2$'))

COLORS = {'power': '#1f77b4', 'torque': '#d62728', 'shape_rate': '#2ca02c',
          'torque_rate': '#9467bd'}


def cost_vs_frequency(model, speed, path, objectives=None, omega=None, title=''):
    """Minimum cost of each objective against frequency, optimum marked (Fig. 3.4)."""
    objectives = objectives or STANDARD_OBJECTIVES
    if omega is None:
        omega = np.geomspace(1.0, 300.0, 300)
    fig, axes = plt.subplots(1, len(objectives), figsize=(4.2 * len(objectives), 3.4),
                             squeeze=False)
    for ax, (name, scale, unit) in zip(axes[0], objectives):
        cost, _ = cost_curve(model, name, speed, omega)
        finite = np.isfinite(cost)
        ax.semilogx(omega[finite], scale * cost[finite], color=COLORS.get(name, 'k'))
        res = solve_optimal_gait(model, name, speed,
                                 frequency_range=(float(omega[0]), float(omega[-1])))
        if res.gait is not None:
            ax.plot([res.gait.omega], [scale * res.gait.cost], 'o', color='k')
            ax.annotate(f'{res.gait.omega:.1f} rad/s', (res.gait.omega, scale * res.gait.cost),
                        textcoords='offset points', xytext=(6, 8), fontsize=9)
        ax.set_xlabel(r'frequency $\omega$ [rad/s]')
        ax.set_ylabel(f'{name} [{unit}]')
        ax.set_title(name.replace('_', ' '))
        ax.grid(True, which='both', alpha=0.3)
        if finite.any():
            lo = np.nanmin(scale * cost[finite])
            hi = np.nanpercentile(scale * cost[finite], 60)
            ax.set_ylim(lo - 0.05 * (hi - lo), hi)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save(fig, path)


def amplitude_phase(gaits, path, title=''):
    """Amplitude [deg] and unwrapped phase [deg] of each actuator along the body."""
    if not isinstance(gaits, (list, tuple)):
        gaits = [gaits]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 5.2), sharex=True)
    for g in gaits:
        idx = np.arange(1, len(g.amplitudes) + 1)
        color = COLORS.get(g.objective)
        ax1.plot(idx, np.degrees(g.amplitudes), 'o-', ms=3, color=color,
                 label=f'{g.objective} ({g.omega:.1f} rad/s)')
        ax2.plot(idx, np.degrees(g.phases - g.phases[0]), 'o-', ms=3, color=color)
    ax1.set_ylabel('amplitude [deg]')
    ax2.set_ylabel('phase [deg] (head = 0)')
    ax2.set_xlabel('actuator (head to tail)')
    ax1.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    if title:
        ax1.set_title(title)
    fig.tight_layout()
    return save(fig, path)


def body_snapshots(plant, gait, path, count=5, title=''):
    """Body shape at ``count`` instants of one period, stacked (Figs. 3.5/3.8)."""
    positions = getattr(plant, 'link_positions', None)
    if positions is None:
        return None
    times = np.arange(count) * gait.period / count
    samples = gait.sample(times)['theta']
    fig, ax = plt.subplots(figsize=(6.5, 1.2 + 0.9 * count))
    pts0 = positions(samples[0])
    span = np.ptp(pts0[:, 0]) + np.ptp(pts0[:, 1])
    for i, theta in enumerate(samples):
        pts = positions(theta) - [0.0, i * 0.35 * span]
        ax.plot(pts[:, 0], pts[:, 1], '-', color='#444', lw=2)
        ax.plot(pts[0, 0], pts[0, 1], 'o', color='#d62728', ms=5)
        ax.text(pts[:, 0].max() + 0.02 * span, pts[:, 1].mean(), f't = {i}T/{count}',
                fontsize=8, va='center')
    ax.set_aspect('equal')
    ax.set_xlabel('x [m] (head marked)')
    ax.set_yticks([])
    ax.set_title(title or f'{gait.objective}: {gait.omega:.1f} rad/s, '
                 f'phase lag {math.degrees(gait.phase_lag):.0f} deg')
    fig.tight_layout()
    return save(fig, path)


def speed_over_time(runs, path, target=None, title='', window=None):
    """Centre-of-mass velocity of simulations over time (Fig. 3.9)."""
    if not isinstance(runs, (list, tuple)):
        runs = [runs]
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    for label, t, v in runs:
        v = np.asarray(v)
        line, = ax.plot(t, v[:, 0], lw=1.2, label=f'{label}: $v_x$')
        if v.shape[1] > 1:
            ax.plot(t, v[:, 1], lw=0.8, ls=':', color=line.get_color(), label=f'{label}: $v_y$')
    if target is not None:
        ax.axhline(target, color='k', ls='--', lw=0.8, label=f'target {target:g} m/s')
    if window is not None:
        ax.axvspan(*window, color='0.85', zorder=0, label='averaging window')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('velocity [m/s]')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return save(fig, path)


def plan_figures(scenario, result, outdir):
    """Write the standard figures of a plan; return the list of paths."""
    os.makedirs(outdir, exist_ok=True)
    paths = []
    model = scenario.model
    speed = scenario.planning['speed']
    if result.gait is not None:
        w = result.gait.omega
        omega = np.geomspace(w / 20, w * 20, 240)
        objs = STANDARD_OBJECTIVES if scenario.family == 'link_chain' else (
            (result.gait.objective, 1.0, 'SI'),)
        paths.append(cost_vs_frequency(model, speed, Path(outdir) / f'{scenario.name}_cost.png',
                                       objectives=objs, omega=omega, title=scenario.name))
        paths.append(amplitude_phase(result.gait, Path(outdir) / f'{scenario.name}_amp_phase.png',
                                     title=scenario.name))
        plant = scenario.bundle.nonlinear
        snap = body_snapshots(plant, result.gait, Path(outdir) / f'{scenario.name}_snapshots.png')
        if snap:
            paths.append(snap)
    return paths


def simulation_figures(scenario, result, run, outdir):
    """Figures of a simulation: velocity over time."""
    path = Path(outdir) / f'{scenario.name}_velocity_{run.dynamics}.png'
    return [speed_over_time([(run.dynamics, run.t, run.v)], path,
                            target=result.gait.speed_target, title=scenario.name)]
