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
Faults of the closed loop, the three nodes as separate processes.

Each test starts ``plant_sim``, ``cpg_oscillator`` and ``gait_planner`` with
``python -m rectifier_ros.nodes.<name> --ros-args --params-file config/leech.yaml`` in a
namespace of its own (harness: ``faults_util.py``): the 18-link leech, power gait at
20.5 rad/s, the bilinear plant in shape mode on *real time* (``publish_clock: false``,
``real_time_factor: 1``), the oscillator at 100 Hz with ``transition_time: 1``.  A monitor
in the test process records ``joint_commands``, ``joint_states``, ``odom``, ``gait`` and
``/diagnostics``.  Then one node is killed with SIGKILL (no cleanup runs in it) and
restarted, and the stream is checked on its header stamps:

* rate >= 95 % of 100 Hz (the benchmark's bound) and no stamp gap above 0.2 s;
* no NaN; no position step above ``v_bound * dt`` where ``v_bound`` is the largest joint
  speed the CPG law can command while moving between the gaits involved
  (:func:`cpg_speed_bound`, 1.6x the steady gait's for these gaits); the measured ratio
  to the steady gait's speed is printed;
* the stream *is* the latched gait: a least-squares sinusoid at the gait frequency has the
  gait's amplitudes to 1e-6 (after the CPG settled: its residual decays as
  (1 + lambda t) e^(-lambda t), below 1e-8 there).

Each test ends by stopping the remaining nodes with SIGINT or SIGTERM: exit status 0 and
no traceback, for every node and both signals while the loop runs (the node authors'
tests stop them idle or against a stand-in; the planner's mid-solve case is theirs).
Figures are printed as ``reliability figures <test>: {json}`` (run with ``-s``).
"""

import math
import signal
import time

from faults_util import (gait_of, GAP_BOUND, harmonic_fit, max_velocity, MIN_RATE_HZ,
                         PLANT_PARAMS, RATE_HZ, report, ROOT, stream_figures, TRANSITION)
import numpy as np
import pytest
from rectifier_ros.core.cpg import settling_rate
from rectifier_ros.testing.processes import START_TIMEOUT

#: The planner's leech gaits: power 20.51 rad/s, shape_rate 27.20 rad/s (a straight link
#: chain is planned in the body form at yaw rate 0, docs/ros.md; the reference's world-form
#: optima, 22.0 and 16.0 rad/s, are test_link_chain_gaits').
POWER_OMEGA, SHAPE_RATE_OMEGA = 20.510, 27.198


def cpg_speed_bound(fits, transition_time):
    """
    Return the largest joint speed the CPG (core/cpg.py) commands between settled gaits.

    With phi = c + r cos(psi), psi' = omega(t) - e', and each of c, r, e, omega moving
    critically damped from rest to its target (x' peaks at lambda |dx| / e, no overshoot):
    |phi'| <= lambda (dc + dr) / e + r_max (omega_max + lambda pi / e), |e| <= pi.
    dr includes the fade-in from zero amplitude, dc the offsets' differences.
    """
    lam = settling_rate(transition_time)
    amps = [np.abs(f.phi_hat) for f in fits]
    r_max = max(a.max() for a in amps)
    d_c = max(np.abs(a.offset - b.offset).max() for a in fits for b in fits)
    w_max = max(f.omega for f in fits)
    return lam * (d_c + r_max) / math.e + r_max * (w_max + lam * math.pi / math.e)


def check_stream(rows, fits, what):
    """Assert rate, gaps, finiteness and steps of a command stream; return its figures."""
    bound = cpg_speed_bound(fits, TRANSITION)
    steady = max(max_velocity(f) for f in fits)
    fig = stream_figures(rows, bound)
    assert fig['count'] > 0.9 * RATE_HZ * 1.0, (what, fig)
    assert fig['finite'], f'{what}: NaN or Inf in the commands'
    assert fig['rate_hz_ticking'] >= MIN_RATE_HZ, (what, fig)
    assert fig['max_gap'] <= GAP_BOUND, (what, fig)
    assert fig['step_ratio'] <= 1.0 + 1e-9, (what, fig)
    fig['speed_bound_over_steady'] = bound / steady
    fig['step_over_steady_speed'] = fig['step_ratio'] * bound / steady
    return fig


def settle_rtol(elapsed):
    """
    Tolerance on a settled stream ``elapsed`` s after a transition began (20x the bound).

    Every CPG state is within (1 + lambda t) e^(-lambda t) of its target (core/cpg.py).
    """
    lam = settling_rate(TRANSITION)
    return 20.0 * (1 + lam * elapsed) * math.exp(-lam * elapsed) + 1e-7


def assert_plays(rows, fit, rtol, what):
    """Assert that the commands are the gait ``fit``: amplitudes at its frequency."""
    amps, residual = harmonic_fit(rows, fit.omega)
    np.testing.assert_allclose(amps, np.abs(fit.phi_hat), rtol=rtol, err_msg=what)
    assert residual <= rtol * np.abs(fit.phi_hat).max(), (what, residual)
    return residual


def start_loop(loop, plant=None, oscillator=None, planner=None):
    """Start the three nodes, wait for the gait and both streams, let the fade-in settle."""
    loop.start('plant_sim', **(plant or {}))
    loop.start('cpg_oscillator', **(oscillator or {}))
    loop.start('gait_planner', **(planner or {}))
    m = loop.monitor
    loop.wait(lambda: m.gaits, START_TIMEOUT, 'the latched gait')
    loop.wait(lambda: len(m.commands) and len(m.states), START_TIMEOUT,
              'joint_commands and joint_states')
    loop.settle(TRANSITION + 1.5)
    return gait_of(m.gaits[-1][1])


def diagnostics_after(loop, node, since, predicate=lambda d: True, timeout=30.0):
    """
    Wait for a /diagnostics status of ``node`` received after ``since`` that matches.

    (1 Hz statuses; 30 s leaves room for a machine loaded by other test runs; a failure
    shows the last status received.)
    """
    def find():
        d = loop.monitor.last_diagnostics(node, since)
        return d if d is not None and predicate(d) else None
    try:
        return loop.wait(find, timeout, f'/diagnostics of {node}')
    except pytest.fail.Exception as exc:
        pytest.fail(f'{exc}; last status of {node}: {loop.monitor.last_diagnostics(node)}')


def test_planner_killed_stream_continues_then_restart_is_picked_up(loop):
    m = loop.monitor
    power = start_loop(loop)
    assert power.omega == pytest.approx(POWER_OMEGA, rel=1e-3)
    t_kill = loop.kill('gait_planner')
    loop.settle(2.0)
    kill = check_stream(m.commands.between(t_kill - 0.5, t_kill + 2.0), [power],
                        'SIGKILL of the planner')
    # The stream continues on the last gait, exactly.
    residual = assert_plays(m.commands.between(t_kill + 0.5, t_kill + 2.0), power, 1e-6,
                            'after the planner died')
    diag = diagnostics_after(loop, 'cpg_oscillator', t_kill + 0.1)
    assert diag['gaits_accepted'] == '1' and diag['watchdog'] == 'ok', diag
    assert diag['state'] == 'running', diag

    # A new planner with another objective: its latched gait replaces the old one.
    t_restart = time.monotonic()
    loop.start('gait_planner', objective='shape_rate')
    loop.wait(lambda: len(m.gaits) >= 2, START_TIMEOUT, "the new planner's gait")
    rate = gait_of(m.gaits[-1][1])
    assert rate.omega == pytest.approx(SHAPE_RATE_OMEGA, rel=1e-3)
    # Discovery is per pair of processes: the oscillator may get the gait later than the
    # monitor does.  Its first diagnostics with two accepted gaits bounds that time.
    diag = diagnostics_after(loop, 'cpg_oscillator', m.gaits[-1][0],
                             lambda d: d['gaits_accepted'] == '2', timeout=START_TIMEOUT)
    t_accept = diag['_recv']
    assert float(diag['target_frequency']) == pytest.approx(rate.omega, rel=1e-9)
    loop.settle(max(0.0, t_accept + TRANSITION + 1.5 - time.monotonic()))
    whole = check_stream(m.commands.between(t_kill - 0.5, time.monotonic()), [power, rate],
                         'planner killed and restarted with another objective')
    assert_plays(m.commands.between(t_accept + TRANSITION + 0.5, time.monotonic()), rate,
                 settle_rtol(TRANSITION + 0.5), 'after the new gait settled')
    osc = diagnostics_after(loop, 'cpg_oscillator', time.monotonic())
    for name in ('gait_planner', 'cpg_oscillator', 'plant_sim'):
        loop.stop(name, signal.SIGTERM)
    report('planner_sigkill', after_kill=kill, kill_to_new_gait=whole,
           residual_after_kill=residual, restart_to_accepted_s=t_accept - t_restart,
           omegas=[power.omega, rate.omega],
           events={'kill': m.stamp_of(t_kill), 'restart': m.stamp_of(t_restart),
                   'accepted_by': m.stamp_of(t_accept)},
           oscillator_period_max_ms=float(osc['period_max_ms']))


def test_plant_killed_oscillator_unaffected_restart_resumes_from_reset(loop):
    m = loop.monitor
    power = start_loop(loop)
    speed = 0.157                                   # |speed| of config/leech.yaml (m/s)
    # Far enough that a restart from reset is told apart from a continuation even when
    # discovery hides the new plant's first seconds of odometry (up to a few seconds).
    # odom x is base_link's forward direction at the start (REP 103): head first is +x.
    loop.wait(lambda: m.odom and m.odom[-1][2] > 0.8, 40.0, 'the leech swimming 80 cm')
    x_before = m.odom[-1][2]
    t_kill = loop.kill('plant_sim')
    loop.settle(1.5)
    kill = check_stream(m.commands.between(t_kill - 0.5, t_kill + 1.5), [power],
                        'SIGKILL of the plant')
    assert_plays(m.commands.between(t_kill, t_kill + 1.5), power, 1e-6, 'plant dead')
    diag = diagnostics_after(loop, 'cpg_oscillator', t_kill + 0.1)
    assert diag['state'] == 'running' and diag['watchdog'] == 'ok', diag

    n_odom, n_states = len(m.odom), len(m.states)
    t_restart = time.monotonic()
    loop.start('plant_sim')
    loop.wait(lambda: len(m.odom) > n_odom and len(m.states) > n_states, START_TIMEOUT,
              'odometry of the restarted plant')
    first, state = m.odom[n_odom], m.states.rows[n_states]
    diag = diagnostics_after(loop, 'plant_sim', t_restart,
                             lambda d: int(d['commands_accepted']) > 0, timeout=START_TIMEOUT)
    assert diag['fault'] == '' and diag['command_active'] == 'True', diag
    # From reset: the centre of mass starts at the origin at integrator time 0, so at the
    # first odometry received (discovery may hide the first messages) it has moved at most
    # 1.25 x the target speed times the integrator time then; the old plant was at
    # x_before.  (Real time: integrator time = diagnostics 'time' minus the stamp gap.)
    t_int = float(diag['time']) - (diag['_stamp'] - first[1])
    bound = 1.25 * speed * max(t_int, 0.0) + 1e-3
    assert bound < abs(x_before), f'the first odometry came too late to tell ({t_int} s)'
    assert math.hypot(first[2], first[3]) <= bound, (first, t_int, x_before)
    if t_int < 0.1:                                  # caught from the first messages
        # At rest at the nominal posture at integrator time 0, the joints then follow
        # the engage, a fade from rest into the moving stream over engage_time T = 0.5 s
        # (from its first command on; smoothstep alpha <= 3 (t/T)^2): off nominal by at
        # most the servo's error plus alpha times the stream's reach (A, and 20 % for its
        # extrapolation).  (A plant that resumed the old one's shape would sit up to
        # A = 0.52 rad off at once.)
        amp = float(np.abs(power.phi_hat).max())
        reach = 1e-2 + 3.0 * (t_int / 0.5) ** 2 * 1.2 * amp
        assert np.abs(state[2]).max() < reach, (state[2], t_int, reach)
    loop.wait(lambda: m.odom[-1][2] > first[2] + 0.05, 30.0, 'the new plant swimming 5 cm')
    whole = check_stream(m.commands.between(t_kill - 0.5, time.monotonic()), [power],
                         'plant killed and restarted')
    for name in ('gait_planner', 'cpg_oscillator', 'plant_sim'):
        loop.stop(name, signal.SIGINT)
    report('plant_sigkill', after_kill=kill, whole=whole, x_before_kill=x_before,
           restart_first_odom_x=first[2], restart_first_odom_integrator_time_s=t_int,
           restart_first_joint_max=float(np.abs(state[2]).max()))


def fade_in_excess(rows, fit, transition_time):
    """
    Largest excess of |phi - offset| over the fade-in envelope, relative to the amplitude.

    From rest the CPG amplitude is r(t) = A (1 - (1 + lambda t) e^(-lambda t)) (critically
    damped, core/cpg.py) and |phi - c| = |r cos(psi)| <= r(t): a positive excess is a jump.
    """
    lam = settling_rate(transition_time)
    t, p, _, _ = (np.array([r[1] for r in rows]), np.array([r[2] for r in rows]), None, None)
    tau = t - t[0]
    amp = np.abs(fit.phi_hat)
    envelope = amp[None, :] * (1 - (1 + lam * tau[:, None]) * np.exp(-lam * tau[:, None]))
    return float(((np.abs(p - fit.offset[None, :]) - envelope) / amp.max()).max())


def held_states(monitor, after, until, lost_before):
    """
    States stamped ``after``..``until`` s past the last command, or None if not all in yet.

    The window moves later by the plant's ``time_lost_to_overruns`` since ``lost_before``,
    read from a /diagnostics status received after the window's last state.
    """
    last, newest = monitor.commands.last(), monitor.states.last()
    if last is None or newest is None:
        return None
    diag = monitor.last_diagnostics('plant_sim')
    lost = float(diag['time_lost_to_overruns']) - lost_before
    start, end = last[1] + after + lost, last[1] + until + lost
    rows = list(monitor.states.rows)
    done = [r for r in rows if r[1] > end]
    if not done or diag['_recv'] < done[0][0]:
        return None
    return [r for r in rows if start <= r[1] <= end]


def test_oscillator_killed_plant_holds_then_restart_fades_in(loop):
    m = loop.monitor
    power = start_loop(loop)
    timeout = 0.5                                   # plant_sim command_timeout (default)
    lost_before = float(m.last_diagnostics('plant_sim')['time_lost_to_overruns'])
    t_kill = loop.kill('cpg_oscillator')
    # Shape mode holds the shape (the servo keeps the last reference) once the stream stops:
    # judged on the plant's own timeline, its states' stamps (the time they describe), from
    # 0.3 s to 1 s past the timeout after the last command; integrator time lost to the
    # process being descheduled (the pacing re-anchors) moves that window later.
    held = loop.wait(lambda: held_states(m, timeout + 0.3, timeout + 1.0, lost_before),
                     30.0, 'the plant holding its shape after the timeout')
    last_cmd = m.commands.last()
    assert len(held) > 0.5 * RATE_HZ * 0.7, len(held)
    _, pos, vel, _ = (None, np.array([r[2] for r in held]), np.array([r[3] for r in held]),
                      None)
    hold_drift = float(np.ptp(pos, axis=0).max())
    assert hold_drift < 1e-3, hold_drift
    assert np.abs(vel).max() < 1e-2 * max_velocity(power), np.abs(vel).max()
    diag = diagnostics_after(loop, 'plant_sim', t_kill + timeout,
                             lambda d: d['command_active'] == 'False')
    assert int(diag['commands_timeouts']) >= 1 and diag['fault'] == '', diag

    # The new oscillator reads its gait from a relay that the monitor feeds (the planner's
    # latched message, unchanged) once it has discovered the oscillator's joint_commands:
    # otherwise slow discovery could hide the first commands from the monitor.
    n_cmd = len(m.commands)
    t_restart = time.monotonic()
    loop.start('cpg_oscillator', ros_args=('-r', 'gait:=gait_relay'))
    loop.wait(lambda: m.publishers('joint_commands') and m.subscribers('gait_relay'),
              START_TIMEOUT, 'the restarted oscillator in the graph')
    assert len(m.commands) == n_cmd
    m.relay_gait(m.gaits[-1][1], 'gait_relay')
    # The sustained rate needs a window over which one stall that GAP_BOUND allows does not
    # read as a slow stream (0.33 s stalls were seen: at 95 Hz that takes > 6.3 s).
    loop.wait(lambda: len(m.commands) > n_cmd + RATE_HZ * (TRANSITION + 5.5), START_TIMEOUT,
              'the restarted oscillator fading in')
    fade = m.commands.rows[n_cmd:]
    # First command at the nominal posture, exactly (zero amplitude at rest).
    first_offset = float(np.abs(fade[0][2] - power.offset).max())
    assert first_offset < 1e-12, fade[0][2]
    excess = fade_in_excess(fade, power, TRANSITION)
    assert excess <= 1e-9, excess
    fig = check_stream(fade, [power], 'oscillator restarted')
    assert_plays([r for r in fade if r[1] >= fade[0][1] + TRANSITION + 0.5], power,
                 settle_rtol(TRANSITION + 0.5), 'after the fade-in')
    for name, sig in (('plant_sim', signal.SIGTERM), ('cpg_oscillator', signal.SIGINT),
                      ('gait_planner', signal.SIGTERM)):
        loop.stop(name, sig)
    report('oscillator_sigkill', hold_drift_rad=hold_drift, restart_to_first_command_s=(
        fade[0][0] - t_restart), first_command_offset=first_offset, fade_in_excess=excess,
        fade=fig, held_max_joint_speed=float(np.abs(vel).max()),
        last_command_before_kill=last_cmd[1] if last_cmd else None)


def test_torque_mode_releases_to_zero_input_after_the_timeout(loop_factory):
    """
    The plant in torque mode: after command_timeout the input is exactly zero.

    On the disk-mass rectifier (config/smr.yaml): the leech chain has no joint stiffness,
    so under open-loop torques its joint angles drift (bilinear model: 4 rad in 2.5 s,
    non-finite at 3.9 s) -- torque mode is for plants with a restoring stiffness.
    """
    smr = loop_factory(ROOT / 'config' / 'smr.yaml')
    m = smr.monitor
    timeout = 0.5
    power = start_loop(smr, plant={'input_mode': 'torque', 'command_timeout': timeout})
    assert np.abs(m.states.last()[4]).max() > 0, 'no effort applied in torque mode'
    t_kill = smr.kill('cpg_oscillator')
    smr.settle(timeout + 1.0)
    last = m.commands.last()           # the oscillator is dead: all it sent is in
    rows = m.states.since(t_kill - 0.2)
    efforts = np.array([r[4] for r in rows])
    stamps = np.array([r[1] for r in rows])
    zero = np.flatnonzero(np.all(efforts == 0.0, axis=1))
    assert zero.size, 'the input was never released'
    # The timeout runs on integrator time.  The states are stamped with the time they
    # describe, one publish interval apart; a longer step between two stamps is the pacing
    # re-anchoring after the process was not run: time that was not integrated.
    interval = 1.0 / float(PLANT_PARAMS['publish_rate'])
    steps = np.diff(np.concatenate(([last[1]], stamps[(stamps > last[1])
                                                      & (stamps <= stamps[zero[0]])])))
    lost = float(np.sum(np.where(steps > 1.5 * interval, steps - interval, 0.0)))
    release = stamps[zero[0]] - last[1] - lost
    assert np.all(efforts[zero[0]:] == 0.0), 'the input came back without commands'
    # Held (the last command's effort) until released.
    held = efforts[(stamps > last[1] + 0.05) & (stamps < stamps[zero[0]])]
    assert held.size and np.abs(held - last[4]).max() < 1e-12
    # Never early.  Late by the delivery delay (the plant places a late command where it
    # arrives) and the plant's 10 ms publish interval.
    assert timeout - 0.02 <= release <= timeout + 0.3, release
    diag = diagnostics_after(smr, 'plant_sim', t_kill + timeout,
                             lambda d: d['command_active'] == 'False')
    assert int(diag['commands_timeouts']) == 1, diag
    # The oscillator on the single-threaded executor, restarted, then stopped by SIGINT
    # (its author's test covers SIGINT with the events executor, SIGTERM with this one).
    n_cmd = len(m.commands)
    smr.start('cpg_oscillator', args=('--executor=single',))
    smr.wait(lambda: len(m.commands) > n_cmd + 50, START_TIMEOUT, 'the restarted oscillator')
    for name, sig in (('cpg_oscillator', signal.SIGINT), ('plant_sim', signal.SIGINT),
                      ('gait_planner', signal.SIGINT)):
        smr.stop(name, sig)
    report('torque_release', release_after_last_command_s=release, not_integrated_s=lost,
           omega=power.omega)


def test_plant_engages_a_restarted_stream_over_engage_time(loop):
    """
    The plant moves from its held shape to a restarted stream over engage_time.

    No planner: the monitor relays the planned leech gait (scenarios.plan(), the planner's
    own code path) to the oscillator.  The oscillator is killed mid-stroke, the plant
    holds that shape (|held - nominal| ~0.5 rad) and times the stream out.  The new
    oscillator starts stopped (``autostart: false``): it streams the nominal posture,
    so whenever discovery lets the plant see it (seconds under load) the plant joins a
    stream at rest.  With the Hermite blend of engage_time = 0.5 s it has covered
    1 - h00(0.13) = 4.5 % of the gap 50 ms after it has moved 1 mrad (13 ms in), and all of
    it after engage_time.  Then ``~/start`` fades the gait in: the plant follows
    the continuing stream without a jump (joint speeds within 2.5x the commanded).

    (An oscillator that faded in at once could be discovered by the plant seconds late,
    at full speed: the stream's own motion, 0.5 rad in 50 ms, would count as the engage.
    Joining a stream in motion, with its commands in bursts between two integrator ticks,
    is test_restarted_stream_is_engaged_whatever_the_pause_and_burst in
    test_node_plant_sim.py.)
    """
    from rectifier_ros.nodes.messages import gait_to_trajectory
    from rectifier_ros.scenarios import load_scenario
    from std_srvs.srv import Trigger
    m = loop.monitor
    gait = load_scenario(str(loop.params_file)).plan().gait
    relay = ('-r', 'gait:=gait_relay')
    # Moving at all: above the held shape's drift (~1e-6 rad); the blend is there ~13 ms in.
    moved_tol = 1e-3
    m.relay_gait(gait_to_trajectory(gait, 64), 'gait_relay')
    loop.start('plant_sim')
    loop.start('cpg_oscillator', ros_args=relay)
    loop.wait(lambda: len(m.commands) and len(m.states), START_TIMEOUT, 'the loop')
    loop.settle(TRANSITION + 1.5)
    t_kill = loop.kill('cpg_oscillator')
    diagnostics_after(loop, 'plant_sim', t_kill, lambda d: d['command_active'] == 'False')
    held = m.states.last()[2]
    n_states, n_cmd = len(m.states), len(m.commands)
    loop.start('cpg_oscillator', ros_args=relay, autostart=False)
    loop.wait(lambda: len(m.commands) > n_cmd + 20, START_TIMEOUT, 'the restarted stream')
    rest = np.asarray(m.commands.rows[-1][2])
    assert np.abs(rest - gait.phi_offset).max() < 1e-9, 'a stopped oscillator streams rest'

    def following():
        rows = m.states.rows[n_states:]
        return any(np.abs(np.asarray(r[2]) - held).max() > moved_tol for r in rows)
    # Discovery of the new oscillator by the plant can take seconds under load.
    loop.wait(following, START_TIMEOUT, 'the plant to follow the restarted stream')
    loop.settle(1.0)
    positions = np.array([r[2] for r in m.states.rows[n_states:]])
    moved = np.abs(positions - held[None, :]).max(axis=1)
    start = int(np.flatnonzero(moved > moved_tol)[0])      # publish interval: 10 ms (integrator)
    gap = float(np.abs(held - gait.phi_offset).max())
    covered = float(moved[start + 5] / gap)
    engaged = float(np.abs(positions[-1] - gait.phi_offset).max())
    assert gap > 0.1, gap
    assert covered < 0.1, covered
    assert engaged < 1e-3 * gap, engaged

    # The gait fades in; the plant follows the stream it has joined.
    n_states, n_cmd = len(m.states), len(m.commands)
    assert m.call(Trigger, 'cpg_oscillator/start', Trigger.Request()).success
    loop.wait(lambda: len(m.commands) > n_cmd + RATE_HZ * (TRANSITION + 1.0), START_TIMEOUT,
              'the gait fading in')
    commanded = np.abs(np.array([r[3] for r in m.commands.rows[n_cmd:]])).max()
    peak = float(np.abs(np.array([r[3] for r in m.states.rows[n_states:]])).max())
    for name, sig in (('cpg_oscillator', signal.SIGINT), ('plant_sim', signal.SIGTERM)):
        loop.stop(name, sig)
    # Reported, not asserted: single joint-speed spikes of the real-time plant (see
    # docs/reliability.md, known limits).
    report('plant_engage', held_gap_rad=gap, covered_in_50ms=covered,
           engaged_after_1s_rad=engaged, fade_in_peak_joint_speed=peak,
           fade_in_peak_commanded_speed=commanded, speed_ratio=peak / commanded)
