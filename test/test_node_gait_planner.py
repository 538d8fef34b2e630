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
The gait_planner node in-process: own rclpy Context and executor, bounded spins.

Expected gaits are checked against the closed form of the disk-mass rectifier
(section 3.2.1, power objective; derived again in rectifier_ros/models/smr/closed_form.py):
omega = (1 + s)|w|, s = sqrt(d_c / (1 + d_c)), amplitude alpha = sqrt(a_c / s),
cycle-average cost a d_c (1 + sqrt(1 + 1/d_c))^2 w^2, with a_c = a/c, d_c = d/c and
w the disk speed.  (Table 3.2 prints the amplitude as sqrt(a_c) sqrt(1 + 1/d_c); the
proof gives alpha^2 = a_c / s, which the solver reproduces.)
"""

import json
import math
from pathlib import Path
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rectifier_ros.core.errors import RectifierValueError
from rectifier_ros.core.plan_worker import PlanOutcome, PlanWorker
from rectifier_ros.models import registry, smr
from rectifier_ros.nodes.gait_planner import GaitPlanner
from rectifier_ros.nodes.messages import gait_to_trajectory
from rectifier_ros.nodes.messages import MAX_JOINTS, MAX_POINTS
from rectifier_ros.nodes.planner_params import NODE_PARAMETERS, STATUSES
from rectifier_ros.nodes.ros_util import parameter_values
from rectifier_ros.scenarios import PLANNING_PARAMETERS, read_parameters

CONFIG = Path(__file__).resolve().parent.parent / 'config'
SMR = CONFIG / 'smr.yaml'
LEECH = CONFIG / 'leech.yaml'
PLANNING_NAMES = {s.name for s in PLANNING_PARAMETERS}
#: Optimal frequency: the solver refines omega to OMEGA_RTOL = 1e-10; 1e-7 leaves margin
#: for the conditioning of the eigenproblem.  Cost and amplitude are smooth at the optimum
#: (first-order stationary), so they are at least as accurate.
RTOL_OMEGA = 1e-7
#: The speed constraint is met by scaling the eigenvector exactly: round-off only.
RTOL_SPEED = 1e-9


def smr_power_optimum(speed, friction=1.0, actuator_loss=0.5, bearing_friction=0.2):
    """Closed-form power-optimal SMR gait (see the module docstring)."""
    a_c, d_c = bearing_friction / friction, actuator_loss / friction
    s = math.sqrt(d_c / (1.0 + d_c))
    return {'frequency': (1.0 + s) * abs(speed), 'amplitude': math.sqrt(a_c / s),
            'cost': bearing_friction * d_c * (1.0 + math.sqrt(1.0 + 1.0 / d_c)) ** 2 * speed ** 2}


def times(msg):
    """time_from_start of every point (s)."""
    return np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                     for p in msg.points])


def period_of(msg):
    """Period of a gait message: N uniform samples on [0, T)."""
    t = times(msg)
    return t[-1] * len(t) / (len(t) - 1)


def twist(axes, speed):
    """
    Return the TwistStamped (the default cmd_vel type) that commands model ``speed``.

    REP 103 through the model's base_link axes: the disk-mass rectifier's speed is its
    disk's angular velocity, ``angular.z = -speed`` (models/base_link.py).
    """
    msg = TwistStamped()
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z = \
        axes.twist_from_model(float(speed))
    return msg


def diag_values(array_msg, node_name):
    """{key: value} of the planner's status in a DiagnosticArray (None if absent)."""
    for status in array_msg.status:
        if status.hardware_id == node_name:
            return status, {kv.key: kv.value for kv in status.values}
    return None, None


NO_START = ['-p', 'plan_on_start:=false']


# -- parameters ---------------------------------------------------------------------------
@pytest.mark.parametrize('path', sorted(CONFIG.glob('*.yaml')), ids=lambda p: p.stem)
def test_parameters_and_descriptors_from_shipped_yaml(planner, path):
    h = planner(params_file=path, cli=NO_START)
    shipped = read_parameters(path)
    family = shipped['model']
    for name, value in shipped.items():
        if name in PLANNING_NAMES or name.startswith(f'{family}.'):
            assert h.value(name) == value, name
    module = registry.family_module(family)
    specs = [(s.name, s) for s in PLANNING_PARAMETERS + NODE_PARAMETERS]
    specs += [(f'{family}.{s.name}', s) for s in module.PARAMETERS]
    for name, spec in specs:
        d = h.node.describe_parameter(name)
        assert d.description, name
        assert d.read_only == (name in ('scenario', 'model')), name
        if spec.min is not None and spec.type_name == 'double':
            assert d.floating_point_range[0].from_value == spec.min, name
        if spec.min is not None and spec.type_name == 'int':
            assert d.integer_range[0].from_value == spec.min, name
        if spec.choices:
            assert all(str(c) in d.additional_constraints for c in spec.choices), name
    assert h.node.describe_parameter('samples_per_cycle').integer_range[0].to_value == \
        MAX_POINTS
    assert 1 <= h.node.model.n_actuators <= MAX_JOINTS
    if path in (SMR, LEECH):
        assert h.node.model.n_actuators == (2 if path == SMR else 17)


def test_scenario_parameter_gives_defaults_and_explicit_values_win(planner, tmp_path):
    custom = tmp_path / 'custom.yaml'
    custom.write_text('/**:\n  ros__parameters:\n    model: smr\n    speed: 0.5\n'
                      '    objective: torque\n    smr:\n      mass: 0.3\n')
    h = planner(overrides=[('scenario', str(custom)), ('speed', 0.7), ('plan_on_start', False)])
    assert h.value('model') == 'smr'                # from the scenario
    assert h.value('smr.mass') == 0.3               # from the scenario
    assert h.value('objective') == 'torque'         # from the scenario
    assert h.value('speed') == 0.7                  # the explicit value wins
    assert h.value('smr.friction') == 1.0           # schema default
    h2 = planner(overrides=[('scenario', 'smr'), ('plan_on_start', False)])
    assert h2.value('model') == 'smr' and h2.value('speed') == 1.0


@pytest.mark.parametrize('cli, overrides, words', [
    (['-p', 'smr.mass:=1'], (), ['smr.mass', 'double']),          # int for a double
    (['-p', 'speed:=0.0'], (), ['speed', 'nonzero']),
    (['-p', 'smr.mass:=-1.0'], (), ['smr.mass']),
    ([], [('scenario', 'no_such_scenario')], ['no_such_scenario']),
    ([], [('model', 'no_such_family')], ['no_such_family']),
])
def test_invalid_startup_parameters_raise_naming_the_field(ros_context, cli, overrides, words):
    with pytest.raises(RectifierValueError) as info:
        GaitPlanner(context=ros_context,
                    cli_args=['--ros-args', '--params-file', str(SMR)] + cli,
                    parameter_overrides=[Parameter(k, value=v) for k, v in overrides])
    for word in words:
        assert word in str(info.value)


REJECTED = [
    (SMR, {'speed': 0.0}, 'speed must be nonzero'),
    (SMR, {'frequency_min': 5.0, 'frequency_max': 2.0}, 'reversed'),
    (SMR, {'frequency_min': 5.0}, 'frequency_max must both be set'),
    (SMR, {'objective': 'nonsense'}, 'unknown objective'),
    (SMR, {'objective': 'power+-1*torque'}, '>= 0'),
    (SMR, {'smr.mass': -1.0}, 'smr.mass'),
    (SMR, {'speed': 1}, 'type'),                                   # int for a double
    (SMR, {'joint_names': ['only_one']}, 'joint_names has 1 entries'),
    (SMR, {'joint_names': ['a', 'a']}, 'duplicate'),
    (SMR, {'model': 'link_chain'}, 'read-only'),
    (SMR, {'samples_per_cycle': 2}, 'samples_per_cycle'),
    (LEECH, {'link_chain.n_links': 1}, 'link_chain.n_links'),
    (LEECH, {'link_chain.mass': -0.001}, 'link_chain.mass'),
    (LEECH, {'link_chain.posture': 'explicit'}, 'eta'),              # the model cannot be built
    (LEECH, {'link_chain.inertia_rule': 'explicit'}, 'link_inertia'),
]


@pytest.mark.parametrize('path, values, reason', REJECTED)
def test_rejected_set_keeps_old_values_and_node_keeps_serving(planner, path, values, reason):
    h = planner(params_file=path, cli=NO_START)
    before = parameter_values(h.node)
    result = h.set_params(values)
    assert not result.successful
    assert reason in result.reason
    assert parameter_values(h.node) == before
    assert h.node.counts['rejected_parameter_sets'] == 1
    ok, payload = h.call_plan()
    assert ok and payload['status'] == 'ok'
    assert payload['speed_target'] == before['speed']


# -- the service, the latched gait ----------------------------------------------------------
def test_plan_service_response_and_gait_message_match_closed_form(planner):
    h = planner(params_file=SMR, cli=NO_START)
    gaits = h.subscribe()
    ok, p = h.call_plan()
    assert ok
    ref = smr_power_optimum(1.0)
    assert p['status'] == 'ok' and p['published'] is True and p['trigger'] == 'service'
    assert p['objective'] == 'power' and p['model'] == 'smr'
    assert p['frequency'] == pytest.approx(ref['frequency'], rel=RTOL_OMEGA)
    gait = h.node.gait
    assert gait.period == pytest.approx(2 * math.pi / gait.omega, rel=1e-12)
    # The answer rounds the gait's values to 10 significant digits, phases to 1e-6 rad.
    assert p['period'] == pytest.approx(gait.period, rel=5e-10)
    assert p['frequency'] == pytest.approx(gait.omega, rel=5e-10)
    assert p['cost'] == pytest.approx(ref['cost'], rel=RTOL_OMEGA)
    assert p['speed_target'] == 1.0
    assert p['speed_predicted'] == pytest.approx(1.0, rel=RTOL_SPEED)
    assert p['beta'] == 1.0
    assert [j['name'] for j in p['joints']] == ['rho_1', 'rho_2']
    for j in p['joints']:
        assert j['amplitude'] == pytest.approx(ref['amplitude'], rel=RTOL_OMEGA)
    # Counterclockwise circle for a positive disk speed: rho_1 leads rho_2 by pi/2.
    assert gait.phase_lag == pytest.approx(math.pi / 2, abs=1e-9)
    assert p['phase_lag'] == pytest.approx(math.pi / 2, abs=5e-7 + 1e-9)
    assert p['solve_time'] > 0 and 'reason' not in p
    assert h.spin_until(lambda: gaits, 5.0)
    msg = gaits[-1]
    assert list(msg.joint_names) == ['rho_1', 'rho_2']
    assert len(msg.points) == 64
    t = times(msg)
    # time_from_start is rounded to 1 ns by the message
    np.testing.assert_allclose(t, np.arange(64) * gait.period / 64, atol=2e-9)
    # positions rho_i(t) = alpha cos(omega t + phase_i) (nominal posture 0 for the SMR)
    pos = np.array([pt.positions for pt in msg.points])
    for i, (a, phase) in enumerate(zip(gait.amplitudes, gait.phases)):
        expected = a * np.cos(gait.omega * t + phase)
        np.testing.assert_allclose(pos[:, i], expected, atol=1e-8)
        # ... and the answer carries them rounded: 10 significant digits, 1e-6 rad
        assert p['joints'][i]['amplitude'] == pytest.approx(a, rel=5e-10)
        assert p['joints'][i]['phase'] == pytest.approx(phase, abs=5e-7 + 1e-15)
    eff = np.array([pt.effort for pt in msg.points])
    assert np.all(np.isfinite(eff)) and np.ptp(eff) > 0
    assert msg.header.stamp.sec > 0      # stamped from the node clock (wall time here)


@pytest.mark.parametrize('path', [SMR, LEECH], ids=['smr', 'leech'])
def test_published_gait_is_exactly_the_gait_message(planner, path):
    """What arrives on ``gait`` is exactly gait_to_trajectory's message of the planned gait."""
    h = planner(params_file=path, cli=NO_START)
    gaits = h.subscribe()
    ok, p = h.call_plan()
    assert ok and h.spin_until(lambda: gaits, 10.0)
    received = gaits[-1]
    assert received.header.stamp.sec > 0
    expected = gait_to_trajectory(h.node.gait, p['samples_per_cycle'],
                                  stamp=received.header.stamp)
    assert received == expected


def test_plan_outcome_json_fast_path_and_fallback_agree():
    plain = {'b': 1.5, 'a': [1, 2.0, 'x', None, True], 'c': {'d': np.float64(0.25)}}
    assert PlanOutcome(True, 'ok', plain).to_json() == \
        '{"a": [1, 2.0, "x", null, true], "b": 1.5, "c": {"d": 0.25}}'
    odd = {'n': np.int64(3), 'nan': float('nan'), 'inf': np.float64(np.inf), 't': (1, 2),
           'flag': np.bool_(True)}
    assert json.loads(PlanOutcome(False, 'failed', odd).to_json()) == \
        {'n': 3, 'nan': None, 'inf': None, 't': [1, 2], 'flag': True}


def test_plan_worker_runs_the_newest_job_and_drops_waiting_ones():
    notified = threading.Semaphore(0)
    worker = PlanWorker(notified.release)
    gate, started = threading.Event(), threading.Event()

    def first():
        started.set()
        assert gate.wait(10.0)
        return threading.current_thread()

    assert worker.submit(1, first) == []
    assert started.wait(10.0) and worker.running == 1
    assert worker.submit(2, lambda: 2) == []
    assert worker.submit(3, lambda: 1 / 0) == [2]        # 2 waited: replaced, never runs
    assert worker.pending == 3
    gate.set()
    assert notified.acquire(timeout=10.0) and notified.acquire(timeout=10.0)
    ends = worker.finished()
    assert [e.key for e in ends] == [1, 3] and worker.finished() == []
    thread = ends[0].value
    assert thread is not threading.current_thread() and thread.daemon
    assert ends[0].error is None and isinstance(ends[1].error, ZeroDivisionError)
    worker.stop()
    thread.join(10.0)
    assert not thread.is_alive()
    assert worker.submit(4, lambda: 4) == []              # a later job starts a new thread
    assert notified.acquire(timeout=10.0) and worker.finished()[0].value == 4
    worker.stop()


def test_failures_report_status_and_keep_last_good_gait_latched(planner):
    h = planner(params_file=SMR, cli=['-p', 'replan_on_change:=false'])
    assert h.spin_until(lambda: h.node.last_outcome is not None, 10.0)
    assert h.node.last_outcome.ok and h.node.last_outcome.payload['trigger'] == 'start'
    good = smr_power_optimum(1.0)['frequency']
    # A search range above the optimum: the best gait lies on the lower end.
    assert h.set_params({'frequency_min': 3.0, 'frequency_max': 10.0}).successful
    ok, p = h.call_plan()
    assert not ok
    assert p['status'] == 'boundary' and p['boundary'] == 'lower'
    assert 'boundary' in p['message'] and p['published'] is False and p['latched_gait']
    # Infeasible: the mass must circle faster than the disk turns; at omega = w (= 1) no
    # orbit drives the disk (alpha^2 = a_c w / (omega - w) has no solution).
    assert h.set_params({'frequency': 1.0}).successful
    ok, p = h.call_plan()
    assert not ok and p['status'] == 'infeasible' and 'no positive eigenvalue' in p['message']
    # Infeasible: at omega = 2 the orbit needs alpha = sqrt(0.2) = 0.447 > the bound 1e-3.
    assert h.set_params({'frequency': 2.0, 'max_amplitude': 1e-3}).successful
    ok, p = h.call_plan()
    assert not ok and p['status'] == 'infeasible' and 'amplitude bound' in p['message']
    # A late subscriber (transient local on both sides) still gets the first gait.
    late = h.subscribe()
    assert h.spin_until(lambda: late, 5.0)
    assert len(late) == 1
    assert period_of(late[0]) == pytest.approx(2 * math.pi / good, rel=1e-6)
    assert h.node.counts['plan_failures'] == 3 and h.node.counts['plans_served'] == 1


def test_infeasible_without_rectification(planner):
    # Isotropic drag (c_t = c_n): Y(omega) has no positive eigenvalue, nothing swims.
    h = planner(params_file=LEECH, cli=NO_START + ['-p', 'link_chain.ct_per_half_length:=0.8'])
    ok, p = h.call_plan()
    assert not ok and p['status'] == 'infeasible' and 'no rectification' in p['message']
    assert h.node.gait is None


def test_amplitude_bound_refuses_and_explains(planner):
    h = planner(params_file=SMR, cli=NO_START + ['-p', 'replan_on_change:=false'])
    gaits = h.subscribe()
    assert h.call_plan()[0]
    assert h.spin_until(lambda: gaits, 5.0)
    alpha = smr_power_optimum(1.0)['amplitude']            # 0.5886
    assert h.set_params({'max_shape_amplitude': 0.5}).successful
    ok, p = h.call_plan()
    assert not ok and p['status'] == 'amplitude'
    assert 'small oscillations' in p['message'] and 'allow_large_amplitude' in p['message']
    assert p['amplitude_check']['value'] == pytest.approx(alpha, rel=RTOL_OMEGA)
    # shape_norm = ||theta_hat|| = sqrt(2) alpha for the circle
    assert h.set_params({'max_shape_amplitude': 0.7,
                         'max_shape_amplitude_measure': 'shape_norm'}).successful
    ok, p = h.call_plan()
    assert not ok and p['amplitude_check']['value'] == pytest.approx(math.sqrt(2) * alpha)
    h.spin_for(0.3)
    assert len(gaits) == 1                                   # nothing new was published
    assert h.set_params({'allow_large_amplitude': True}).successful
    ok, p = h.call_plan()
    assert ok
    assert h.spin_until(lambda: len(gaits) == 2, 5.0)


def test_joint_names_rename_the_gait(planner):
    h = planner(params_file=SMR, cli=NO_START)
    gaits = h.subscribe()
    assert h.set_params({'joint_names': ['x_slider', 'y_slider']}).successful   # re-plans
    assert h.spin_until(lambda: gaits, 5.0)
    assert list(gaits[-1].joint_names) == ['x_slider', 'y_slider']
    assert h.node.last_outcome.payload['trigger'] == 'parameters'


# -- cmd_vel --------------------------------------------------------------------------------
def test_cmd_vel_replans_rate_limited_latest_wins(planner):
    interval = 0.5
    h = planner(params_file=SMR, cli=['-p', f'cmd_vel_min_interval:={interval}'])
    gaits = h.subscribe()
    assert h.spin_until(lambda: gaits, 10.0)
    pub = h.probe.create_publisher(TwistStamped, '/cmd_vel', 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)
    start_attempts = h.node.counts['plan_attempts']
    received = h.node.counts['cmd_vel_received']
    for speed in (1.2, 1.4, 1.6):
        pub.publish(twist(h.node.axes, speed))
    assert h.spin_until(lambda: h.node.counts['cmd_vel_received'] == received + 3, 5.0)
    assert h.spin_until(lambda: h.value('speed') == 1.6 and h.node.gait.speed_target == 1.6,
                        10.0 + interval)
    h.spin_for(interval + 0.2)       # a trailing plan would have run by now
    plans = h.node.counts['plan_attempts'] - start_attempts
    # The first value may plan at once (leading edge); the rest coalesce into one.
    assert 1 <= plans <= 2
    assert h.node.counts['replans_coalesced'] >= 1
    skipped = 2 * math.pi / smr_power_optimum(1.4)['frequency']
    assert all(abs(period_of(g) / skipped - 1) > 1e-3 for g in gaits)   # 1.4 never planned
    p = h.node.last_outcome.payload
    assert p['trigger'] == 'cmd_vel' and p['speed_target'] == 1.6
    assert p['speed_predicted'] == pytest.approx(1.6, rel=RTOL_SPEED)
    assert period_of(gaits[-1]) == pytest.approx(
        2 * math.pi / smr_power_optimum(1.6)['frequency'], rel=1e-6)

    # Ignored: deadband and non-finite values; the same speed again does not re-plan.
    attempts = h.node.counts['plan_attempts']
    for x in (0.0, 1e-4, math.nan, math.inf, 1.6):
        pub.publish(twist(h.node.axes, x))
    assert h.spin_until(lambda: h.node.counts['cmd_vel_unchanged'] == 1, 5.0 + interval)
    c = h.node.counts
    assert c['cmd_vel_ignored_deadband'] == 2 and c['cmd_vel_ignored_nonfinite'] == 2
    assert c['plan_attempts'] == attempts and h.value('speed') == 1.6

    # Out of the speed range: rejected by the parameter check, the gait stays.
    pub.publish(twist(h.node.axes, 500.0))
    assert h.spin_until(lambda: h.node.counts['cmd_vel_rejected'] == 1, 5.0 + interval)
    assert h.node.last_outcome.status == 'invalid' and h.value('speed') == 1.6
    assert h.node.gait.speed_target == 1.6


# -- names, diagnostics ---------------------------------------------------------------------
def test_namespace_and_remapping(planner):
    h = planner(params_file=SMR, namespace='robot1', cli=['-r', 'gait:=gait_alt'])
    assert h.name == '/robot1/gait_planner'
    alt = h.subscribe('/robot1/gait_alt')
    assert h.spin_until(lambda: alt, 10.0)
    pubs = dict(h.node.get_publisher_names_and_types_by_node('gait_planner', '/robot1'))
    assert '/robot1/gait_alt' in pubs and '/robot1/gait' not in pubs
    subs = dict(h.node.get_subscriber_names_and_types_by_node('gait_planner', '/robot1'))
    assert '/robot1/cmd_vel' in subs
    ok, p = h.call_plan()                       # /robot1/gait_planner/plan_gait
    assert ok and p['status'] == 'ok'


def test_diagnostics_report_outcomes_and_counters(planner):
    h = planner(params_file=SMR, cli=['-p', 'replan_on_change:=false'])
    diags = h.subscribe('/diagnostics', DiagnosticArray, 10)
    assert h.spin_until(lambda: any(diag_values(d, h.name)[1] and
                                    diag_values(d, h.name)[1].get('last_outcome') == 'ok'
                                    for d in diags), 10.0)
    status, values = next(diag_values(d, h.name) for d in reversed(diags)
                          if diag_values(d, h.name)[1])
    assert status.level == DiagnosticStatus.OK
    for key in ('last_outcome', 'solve_time', 'plans_served', 'plan_failures',
                'rejected_parameter_sets', 'cmd_vel_ignored_deadband',
                'cmd_vel_ignored_nonfinite', 'frequency', 'speed_predicted'):
        assert key in values, key
    assert values['plans_served'] == '1' and float(values['solve_time']) > 0
    assert not h.set_params({'speed': 0.0}).successful
    assert h.set_params({'frequency_min': 3.0, 'frequency_max': 10.0}).successful
    diags.clear()
    assert not h.call_plan()[0]                 # publishes diagnostics after the plan

    def after_failure():
        found = [diag_values(d, h.name) for d in diags]
        found = [f for f in found if f[1] and f[1].get('last_outcome') == 'boundary']
        return found[0] if found else None

    status, values = h.spin_until(after_failure, 5.0)
    assert status.level == DiagnosticStatus.WARN    # failed, previous gait still latched
    assert values['rejected_parameter_sets'] == '1' and values['plan_failures'] == '1'
    # ... and the 1 Hz timer keeps publishing.
    diags.clear()
    assert h.spin_until(lambda: diags, 3.0)


def test_closed_form_uses_the_shipped_smr_values():
    specs = {s.name: s.default for s in smr.PARAMETERS}
    shipped = read_parameters(SMR)
    for name, value in (('friction', 1.0), ('actuator_loss', 0.5), ('bearing_friction', 0.2)):
        assert specs[name] == value and shipped[f'smr.{name}'] == value
    assert shipped['speed'] == 1.0 and shipped['objective'] == 'power'
    assert set(STATUSES) >= {'ok', 'invalid', 'infeasible', 'unbounded', 'boundary',
                             'amplitude'}


def test_parameter_storm_replans_coalesced_latest_wins(planner):
    """100 speed updates through the parameter service as fast as they are answered."""
    interval = 0.2
    h = planner(params_file=SMR, cli=['-p', f'cmd_vel_min_interval:={interval}'])
    assert h.spin_until(lambda: h.node.gait is not None, 10.0)
    client = AsyncParameterClient(h.probe, h.name)
    assert h.spin_until(client.services_are_ready, 10.0)
    attempts = h.node.counts['plan_attempts']
    speeds = [0.5 + 0.01 * k for k in range(100)]
    begin = time.monotonic()
    for speed in speeds:
        future = client.set_parameters([Parameter('speed', value=speed)])
        assert h.spin_until(future.done, 10.0)
        assert future.result().results[0].successful
    elapsed = time.monotonic() - begin
    assert h.spin_until(lambda: h.node.gait.speed_target == speeds[-1], 5.0 + interval)
    h.spin_for(interval + 0.1)
    plans = h.node.counts['plan_attempts'] - attempts
    # At most one automatic plan per interval (leading edge), plus the trailing one.
    assert 1 <= plans <= elapsed / interval + 2
    assert h.node.last_outcome.ok
    assert h.node.last_outcome.payload['speed_predicted'] == \
        pytest.approx(speeds[-1], rel=RTOL_SPEED)
