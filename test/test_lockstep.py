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
The lockstep of a plant that owns /clock with its commands (core/lockstep.py, plant_sim).

The rule on its own, against a model of a controller whose timer fires on the plant's clock
(as rcl timers on simulated time do: at most once per published clock value, at the first
one at or past each period boundary, skipping boundaries it missed), and the node driven
without spinning on a fake wall clock.  Nothing here depends on the machine's speed.
"""

import itertools

import pytest
from rclpy.parameter import Parameter
from rectifier_ros.core.lockstep import Lockstep
from rectifier_ros.nodes import plant_sim
from rectifier_ros.nodes.plant_sim import PlantSim
from sensor_msgs.msg import JointState

TICK = 0.005        # the plant's publish interval (s)
DT = 0.001


class Controller:
    """A timer of period ``period`` on the plant's clock; ``late`` clock values unseen."""

    def __init__(self, period, start=0.0):
        self.period, self.next = period, start + period
        self.stamps = []

    def see(self, clock):
        """Return the stamp of the command sent on seeing ``clock`` (None: no fire)."""
        if clock + 1e-12 < self.next:
            return None
        while self.next <= clock + 1e-12:
            self.next += self.period
        self.stamps.append(clock)
        return clock


def run_loop(period, lead, blocks=400, miss=()):
    """
    Plant and controller in lockstep; return (plant times at each command, max lead seen).

    The plant steps one publish interval whenever the rule allows; the controller sees the
    clock after each round, except right after the steps listed in ``miss`` (it was
    descheduled: it sees the clock only a round later, the newest value then, as a depth-1
    clock subscription does).  A round in which neither moves is a deadlock (AssertionError).
    """
    lock = Lockstep(lead=lead, timeout=1.0, dt=DT, max_interval=0.5)
    ctrl = Controller(period)
    t, step, ahead, seen = 0.0, 0, 0.0, []
    lock.command(ctrl.see(0.0) if ctrl.see(0.0) is not None else 0.0)
    for _ in range(blocks):
        moved = False
        if lock.allows(t, wall=0.0):
            t = round(t + TICK, 12)
            step += 1
            moved = True
        if not (moved and step in miss):
            stamp = ctrl.see(t)
            if stamp is not None:
                lock.command(stamp)
                seen.append(t)
                moved = True
        if lock.newest is not None:
            ahead = max(ahead, t - lock.newest)
        assert moved, f'deadlock at t = {t} (period {period}, lead {lead})'
    return seen, ahead, lock


@pytest.mark.parametrize('multiple', [1, 2, 3])
@pytest.mark.parametrize('lead', [1.0, 2.0])
def test_no_deadlock_and_the_plant_never_runs_further_ahead_than_the_lead(multiple, lead):
    period = multiple * TICK
    seen, ahead, lock = run_loop(period, lead)
    assert lock.interval == pytest.approx(period)
    # It starts a publish interval only below newest + lead x interval: at most one
    # publish interval beyond that.
    assert ahead <= lead * period + 1e-9
    assert len(seen) >= 0.9 * 400 * TICK / (period * max(1.0, lead / multiple))


def test_lead_one_at_the_publish_interval_is_exact_lockstep():
    # The plant steps one publish interval per command and the command for each clock value
    # it publishes is in before it steps again: after each round it is never ahead.
    seen, ahead, lock = run_loop(TICK, 1.0)
    assert ahead == 0.0
    assert seen == pytest.approx([TICK * k for k in range(1, 401)])
    assert lock.waits == 0          # wall time does not move in this model


@pytest.mark.parametrize('lead', [1.0, 2.0])
def test_a_controller_that_misses_clock_values_does_not_inflate_the_interval(lead):
    # A descheduled controller sees only the newest clock value and skips the periods it
    # missed.  With lead 1 at the publish interval the plant waits for it instead, so no
    # period is skipped; with lead 2 some are, and the interval estimate (the smallest
    # recent spacing) returns to the period once the controller keeps up again.
    miss = set(range(20, 200)) - set(range(20, 200, 3))
    seen, ahead, lock = run_loop(TICK, lead, blocks=600, miss=miss)
    assert lock.interval == pytest.approx(TICK)
    assert ahead <= lead * TICK + 1e-9
    if lead == 1.0:
        assert seen == pytest.approx([TICK * k for k in range(1, len(seen) + 1)])
        assert len(seen) > 300
    else:
        spacings = {round((b - a) / TICK) for a, b in zip(seen, seen[1:])}
        assert spacings == {1, 2}


def test_free_until_two_stamped_commands_then_bounded_wait_then_released():
    lock = Lockstep(lead=1.0, timeout=0.5, dt=DT, max_interval=0.5)
    assert lock.allows(10.0, wall=0.0) and lock.state == 'free'
    lock.command(0.100)
    assert lock.allows(10.0, wall=0.0) and lock.state == 'free'   # no interval yet
    lock.command(0.105)
    assert lock.limit == pytest.approx(0.110)
    assert lock.allows(0.105, wall=1.0) and lock.state == 'lockstep'
    assert not lock.allows(0.110, wall=1.0) and lock.state == 'waiting'
    assert not lock.allows(0.110, wall=1.5)            # within the bound (0.5 s)
    assert lock.waits == 1 and lock.timeouts == 0
    assert lock.allows(0.110, wall=1.51)               # past it: released, counted
    assert lock.state == 'released' and lock.timeouts == 1
    assert lock.longest_wait == pytest.approx(0.51)
    assert lock.allows(0.5, wall=1.6)                  # steps on without commands
    lock.command(0.500)                                # the next command locks again
    assert lock.state == 'lockstep' or lock.state == 'free'
    lock.command(0.505)
    assert not lock.allows(0.510, wall=2.0) and lock.state == 'waiting'


def test_a_stream_that_stops_or_a_clock_that_goes_back_is_a_new_stream():
    lock = Lockstep(lead=1.0, timeout=1.0, dt=DT, max_interval=0.5)
    for s in (1.0, 1.005, 1.010):
        lock.command(s)
    assert lock.limit == pytest.approx(1.015)
    assert lock.allows(2.0, wall=0.0, active=False)    # timed out: forgotten, free
    assert lock.newest is None and lock.state == 'free'
    for s in (1.0, 1.005):
        lock.command(s)
    lock.command(0.005)                                # ~/reset: the clock went back
    assert lock.newest == pytest.approx(0.005) and lock.interval is None
    # Spacings longer than the command timeout are not a command interval.
    lock.command(0.9)
    assert lock.interval is None


# -- the node -----------------------------------------------------------------------------
def _plant(context, **params):
    values = {'scenario': 'smr', 'publish_clock': True, 'real_time_factor': 0.0,
              'publish_rate': 200.0, 'lockstep_timeout': 0.5, 'command_timeout': 0.5}
    values.update(params)
    return PlantSim(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])


def _command(node, t):
    msg = JointState(name=list(node._cfg.names), effort=[0.0] * len(node._cfg.names))
    ns = int(round(t * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    node._on_command(msg)


@pytest.fixture
def wall(monkeypatch):
    """Replace plant_sim's perf_counter by a fake (the lockstep's wall clock)."""
    now = itertools.count()
    clock = {'t': 0.0}
    monkeypatch.setattr(plant_sim.time, 'perf_counter', lambda: clock['t'] + 1e-9 * next(now))
    return clock


def test_node_steps_one_interval_per_command_and_waits_without_one(ros_context, wall):
    node = _plant(ros_context)
    try:
        assert node.statistics()['lockstep'] is True
        for _ in range(10):                     # free at start-up: the clock runs
            node._on_tick()
        t0 = node._stepper.t
        assert t0 == pytest.approx(10 * TICK)
        _command(node, t0 - TICK)
        _command(node, t0)                      # interval 5 ms: limit t0 + 5 ms
        node._on_tick()
        assert node._stepper.t == pytest.approx(t0 + TICK)
        for _ in range(20):                     # no command: no step, however often
            node._on_tick()
        assert node._stepper.t == pytest.approx(t0 + TICK)
        stats = node.statistics()
        assert stats['lockstep_state'] == 'waiting' and stats['lockstep_waits'] == 1
        for k in range(2, 30):                  # each command steps the plant at once
            _command(node, node._stepper.t)
            assert node._stepper.t == pytest.approx(t0 + k * TICK)
        assert node.statistics()['lockstep_timeouts'] == 0
        node._on_tick()                         # the wait starts (wall 0)
        wall['t'] = 0.49                        # within the bound: still waiting
        node._on_tick()
        assert node._stepper.t == pytest.approx(t0 + 29 * TICK)
        wall['t'] = 0.51                        # past it: steps on, says so
        node._on_tick()
        assert node._stepper.t == pytest.approx(t0 + 30 * TICK)
        stats = node.statistics()
        assert stats['lockstep_timeouts'] == 1 and stats['lockstep_state'] == 'released'
        diagnostics = []
        node._diag_pub.publish = diagnostics.append
        node._on_diagnostics()
        assert diagnostics[0].status[0].level == b'\x01'
        assert 'lockstep released' in diagnostics[0].status[0].message
    finally:
        node.destroy_node()


def test_node_without_lockstep_or_stamps_runs_free(ros_context, wall):
    node = _plant(ros_context, lockstep=False)
    try:
        assert node.statistics()['lockstep'] is False
        _command(node, 0.0)
        for _ in range(20):
            node._on_tick()
        assert node._stepper.t == pytest.approx(20 * TICK)
    finally:
        node.destroy_node()
    node = _plant(ros_context)
    try:
        for _ in range(5):                       # unstamped commands carry no time
            _command(node, 0.0)
            node._on_tick()
        assert node._stepper.t == pytest.approx(5 * TICK)
        assert node.statistics()['lockstep_state'] == 'free'
    finally:
        node.destroy_node()


def test_reset_forgets_the_stream(ros_context, wall):
    node = _plant(ros_context)
    try:
        for _ in range(4):
            node._on_tick()
        _command(node, node._stepper.t - TICK)
        _command(node, node._stepper.t)
        node._on_tick()
        node._on_tick()
        assert node.statistics()['lockstep_state'] == 'waiting'
        node._on_reset(None, type('R', (), {})())
        assert node._stepper.t == 0.0 and node.statistics()['lockstep_state'] == 'free'
        node._on_tick()
        assert node._stepper.t == pytest.approx(TICK)
    finally:
        node.destroy_node()
