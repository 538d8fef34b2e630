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
The demo's step sequences and what it measures over whole periods of the played rhythm.

A period of the rhythm the oscillator actually plays (the regulator changes its
frequency) runs from one maximum of the first joint's command to the next
(:func:`rhythm_edges`: downward zero crossings of its commanded velocity,
interpolated).  Over each such period the base_link twist is the chord of the
odometry poses at its ends (:func:`~rectifier_ros.core.twist_regulator.chord_twist`).
"""

import math
import time

import numpy as np
from rclpy.parameter import Parameter

from ..core.twist_regulator import chord_twist

#: Speed within this fraction of its target counts as settled.
SPEED_RTOL = 0.02
#: Twist steps: speed and yaw-rate tolerances, the yaw's absolute floor (rad/s).
TWIST_SPEED_RTOL, YAW_RTOL, YAW_ATOL = 0.03, 0.05, 0.01


def diagnostic_number(text):
    """Return a /diagnostics value as a number where it is one (None stays None)."""
    for kind in (int, float):
        try:
            return kind(text)
        except (TypeError, ValueError):
            pass
    return text


def parse_speed_steps(text):
    """``'V1,V2,...'`` -> list of speeds (m/s, the ``speed`` parameter's sign)."""
    out = [float(v) for v in str(text).split(',') if v.strip()]
    if not out or not all(math.isfinite(v) and v != 0 for v in out):
        raise ValueError(f'--speed-steps needs finite nonzero speeds, got {text!r}')
    return out


def parse_twist_steps(text):
    """``'VX:WZ,...'`` -> list of ``(linear.x, angular.z)`` (REP 103)."""
    out = []
    for item in str(text).split(','):
        if not item.strip():
            continue
        vx, _, wz = item.partition(':')
        pair = (float(vx), float(wz or 0.0))
        if not all(math.isfinite(v) for v in pair) or pair[0] <= 0:
            raise ValueError(f'--twist-steps needs VX > 0 and finite WZ, got {item!r}')
        out.append(pair)
    if not out:
        raise ValueError('--twist-steps is empty')
    return out


def rhythm_edges(commands, t0, t1):
    """Return the times in ``[t0, t1]`` of the first joint's command maxima (period edges)."""
    arr = np.asarray([(t, v) for t, v in commands if t0 - 1.0 <= t <= t1 + 1.0])
    if len(arr) < 3:
        return np.array([])
    t, v = arr[:, 0], arr[:, 1]
    k = np.nonzero((v[:-1] > 0) & (v[1:] <= 0))[0]
    edges = t[k] + (t[k + 1] - t[k]) * v[k] / (v[k] - v[k + 1])
    return edges[(edges >= t0) & (edges <= t1)]


def _pose(samples, t):
    arr = samples
    return np.array([t] + [np.interp(t, arr[:, 0], arr[:, k]) for k in (1, 2, 3)])


def period_twists(samples, edges):
    """Forward speed and yaw rate (base_link) over each period between ``edges``."""
    arr = np.asarray(samples)
    arr = np.column_stack((arr[:, 0], arr[:, 1], arr[:, 2], np.unwrap(arr[:, 5])))
    out = [chord_twist(_pose(arr, a), _pose(arr, b)) for a, b in zip(edges[:-1], edges[1:])]
    return np.asarray(out).reshape(-1, 2)


def settle_periods(*criteria):
    """
    Periods until every criterion holds and keeps holding (None: never).

    Each criterion is ``(values, target, rtol, atol)``: per-period values within
    ``max(rtol |target|, atol)`` of the target.
    """
    ok = None
    for values, target, rtol, atol in criteria:
        hit = np.abs(np.asarray(values) - target) <= max(rtol * abs(target), atol)
        ok = hit if ok is None else ok & hit
    for k in range(len(ok)):
        if ok[k:].all():
            return k
    return None


def max_joint_step(positions, t0, t1, jump=False):
    """
    Largest change of any joint between consecutive commands stamped in ``[t0, t1]``.

    ``jump``: return ``(step, jump)``, the jump the largest part of a step that the
    commanded velocities do not explain, ``max |dp - (v_k + v_k+1) dt / 2|`` (the
    trapezoidal rule's error, O(dt^3) for a smooth motion; a jump of the command shows
    in full).
    """
    rows = [(t, p, v) for t, p, v in positions if t0 <= t <= t1]
    if len(rows) < 2:
        return (float('nan'), float('nan')) if jump else float('nan')
    t = np.array([r[0] for r in rows])
    dp = np.diff(np.asarray([r[1] for r in rows]), axis=0)
    step = float(np.max(np.abs(dp)))
    if not jump:
        return step
    if not len(rows[0][2]):
        return step, float('nan')
    v = np.asarray([r[2] for r in rows])
    explained = 0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None]
    return step, float(np.max(np.abs(dp - explained)))


def step_report(samples, commands, positions, t0, t1, to_model=None):
    """
    Measure one step over ``[t0, t1]``: per-period twists, achieved (last half), settling.

    ``to_model(vx) -> speed`` converts the base_link speed to the ``speed`` parameter's
    sign (None: leave it in base_link axes).
    """
    edges = rhythm_edges(commands, t0, t1)
    twists = period_twists(samples, edges) if len(edges) > 1 else np.zeros((0, 2))
    speeds = twists[:, 0] if to_model is None else np.array([to_model(v) for v in twists[:, 0]])
    half = max(1, len(twists) // 2)
    return {'periods': int(len(twists)),
            'speed_achieved': float(np.mean(speeds[-half:])) if len(twists) else float('nan'),
            'yaw_rate_achieved': float(np.mean(twists[-half:, 1])) if len(twists) else
            float('nan'),
            'speeds': speeds, 'yaw_rates': twists[:, 1], 'edges': edges,
            'max_joint_step': max_joint_step(positions, t0, t1, jump=True)}


def initial_target(args, scenario, summary):
    """Return the target in force before the steps, as a step gives it."""
    if args.speed_steps:
        return summary['speed_target']
    from ..models.base_link import base_link_axes
    yaw = summary.get('yaw_rate_target', 0.0)
    vx, _, wz = base_link_axes(scenario.bundle).twist_from_model(summary['speed_target'], 0.0,
                                                                 yaw)
    return (vx, wz)


def run_steps(monitor, spin, apply, steps, step_periods, to_model, check, initial=None):
    """
    Command each step with ``apply(step)``; from its new gait on, run ``step_periods``.

    The planner plans in a worker thread while the plant runs on, so the new gait
    arrives some simulated time after the command (``plan_latency``, which depends on
    the machine's load); the step's periods count from the gait's arrival (from the
    command when the step repeats the target in force, ``initial`` for the first step,
    which the planner does not plan again).  ``spin()``
    runs the nodes a little, ``check()`` raises when the run must stop (deadline, a
    process gone).  Returns one dict per step (windows in simulated time).
    """
    out = []
    previous = initial
    for step in steps:
        t_cmd, gaits = monitor.sim_time, len(monitor.gait_times)
        apply(step)
        same = previous is not None and np.allclose(step, previous, rtol=1e-9, atol=0.0)
        previous = step
        while not same and len(monitor.gait_times) == gaits:
            check()
            spin()
        t0 = t_cmd if same else monitor.gait_times[-1]
        while True:
            edges = rhythm_edges(monitor.rhythm, t0, monitor.sim_time)
            if len(edges) > step_periods:
                break
            check()
            spin()
        t1 = float(edges[step_periods])
        report = step_report(monitor.samples, monitor.rhythm, monitor.positions, t0, t1,
                             to_model)
        report['window'] = [t0, t1]
        report['plan_latency'] = t0 - t_cmd
        report['played_period'] = float(np.mean(np.diff(report['edges'][-4:])))
        out.append(report)
    return out


def regulator_values(nodes, monitor, executor, timeout=3.0):
    """Return the oscillator's regulator values: the node in-process, else /diagnostics."""
    for node in nodes:
        if hasattr(node, 'regulator'):
            return node.regulator.values()
    monitor.oscillator_status = {}
    wait_until = time.monotonic() + timeout
    while not monitor.oscillator_status and time.monotonic() < wait_until:
        executor.spin_once(timeout_sec=0.05)
    return {k: diagnostic_number(v) for k, v in monitor.oscillator_status.items()}


def in_model_axes(samples, bundle):
    """
    Odometry samples ``(t, x, y, vx, vy, yaw)`` with position and twist in the model's axes.

    The position in odom turned back into the model's axes (odom is base_link's start
    pose, :mod:`~rectifier_ros.models.base_link`) and the base_link twist as model
    components, as the speed parameter and the bilinear simulation have them.
    """
    from ..models.base_link import base_link_axes
    m = base_link_axes(bundle).matrix[:2, :2].T
    arr = np.array(samples, dtype=float).reshape(-1, 6)
    arr[:, 1:3] = arr[:, 1:3] @ m.T
    arr[:, 3:5] = arr[:, 3:5] @ m.T
    return arr


def to_model_speed(scenario):
    """base_link forward speed -> the ``speed`` parameter's sign (models/base_link.py)."""
    from ..models.base_link import base_link_axes
    axes = base_link_axes(scenario.bundle)
    return lambda vx: float(axes.model_from_twist(vx, 0.0, 0.0)[0])


def step_driver(args, monitor, executor):
    """Return ``apply(step)``: the planner's ``speed`` parameter, or a cmd_vel twist."""
    if args.speed_steps:
        from rclpy.parameter_client import AsyncParameterClient
        client = AsyncParameterClient(monitor, 'gait_planner')

        def apply(speed):
            if not client.wait_for_services(timeout_sec=10.0):
                raise RuntimeError("the planner's parameter services are not up")
            future = client.set_parameters([Parameter('speed', value=float(speed))])
            executor.spin_until_future_complete(future, timeout_sec=10.0)
            if not future.done() or not future.result().results[0].successful:
                raise RuntimeError(f'setting the planner speed to {speed} failed')
        return apply
    from geometry_msgs.msg import TwistStamped
    pub = monitor.create_publisher(TwistStamped, 'cmd_vel', 10)

    def apply(step):
        msg = TwistStamped()
        msg.header.frame_id = 'base_link'
        msg.twist.linear.x, msg.twist.angular.z = step
        pub.publish(msg)
    return apply


def steps_out(args, steps, raw):
    """Return the ``steps`` list of the JSON output."""
    out = []
    for step, rep in zip(steps, raw):
        item = {'window': rep['window'], 'periods': rep['periods'],
                'plan_latency': rep['plan_latency'],
                'played_period': rep['played_period'],
                'speed_achieved': rep['speed_achieved'],
                'max_joint_step': rep['max_joint_step'][0],
                'max_joint_jump': rep['max_joint_step'][1],
                'speeds': [float(v) for v in rep['speeds']]}
        if args.speed_steps:
            item['speed_target'] = step
            item['settle_periods'] = settle_periods((rep['speeds'], step, SPEED_RTOL, 0.0))
        else:
            vx, wz = step
            item.update(speed_target=vx, yaw_rate_target=wz,
                        yaw_rate_achieved=rep['yaw_rate_achieved'],
                        yaw_rates=[float(v) for v in rep['yaw_rates']],
                        settle_periods=settle_periods(
                            (rep['speeds'], vx, TWIST_SPEED_RTOL, 0.0),
                            (rep['yaw_rates'], wz, YAW_RTOL, YAW_ATOL)),
                        label=f'{vx:g} m/s, {wz:+g} rad/s')
            if wz == 0:
                item['heading_drift_per_10_periods'] = abs(
                    rep['yaw_rate_achieved'] * 10 * rep['played_period'])
        out.append(item)
    return out


def path_figure(samples, steps, path, title):
    """Write the odom x-y path of base_link, each step in its own colour."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    arr = np.asarray(samples)
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(arr[:, 1], arr[:, 2], color='0.7', lw=1, label='whole run')
    for k, step in enumerate(steps):
        sel = (arr[:, 0] >= step['window'][0]) & (arr[:, 0] <= step['window'][1])
        label = step.get('label', f'step {k + 1}')
        ax.plot(arr[sel, 1], arr[sel, 2], lw=2, label=label)
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x in odom (m)')
    ax.set_ylabel('y in odom (m)')
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)
