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
One model for all nodes: one params file, one model in planner, oscillator and plant.

A 36-link leech params file (35 joints) given to the three nodes makes all of them use
35 joints, and the closed loop on one executor (the plant owning /clock) swims; a node
on another model refuses what it receives, says so and counts it, and simulates nothing.
"""

from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rectifier_ros.core import simulate
from rectifier_ros.models.base_link import base_link_axes
from rectifier_ros.nodes.cpg_oscillator import CpgOscillator
from rectifier_ros.nodes.gait_planner import GaitPlanner
from rectifier_ros.nodes.messages import gait_to_trajectory
from rectifier_ros.nodes.plant_sim import PlantSim
from rectifier_ros.nodes.ros_util import LATCHED_QOS, STREAM_SUB_QOS
from rectifier_ros.scenarios import load_scenario
from rectifier_ros.testing.harness import node_arguments, NodeHarness
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

ROOT = Path(__file__).resolve().parent.parent
LEECH = ROOT / 'config' / 'leech.yaml'
NO_START = ['-p', 'plan_on_start:=false']


@pytest.fixture
def leech36(tmp_path):
    """config/leech.yaml with 36 links instead of 18 (35 joints)."""
    text = LEECH.read_text(encoding='utf-8')
    assert text.count('n_links: 18') == 1
    path = tmp_path / 'leech36.yaml'
    path.write_text(text.replace('n_links: 18', 'n_links: 36'), encoding='utf-8')
    return path


def _nodes(context, path, planner=(), oscillator=(), plant=()):
    return (GaitPlanner(**node_arguments(context, path, overrides=planner)),
            CpgOscillator(**node_arguments(context, path, overrides=oscillator)),
            PlantSim(**node_arguments(context, path, overrides=plant)))


def test_one_params_file_gives_every_node_the_same_model(ros_context, leech36):
    nodes = _nodes(ros_context, leech36, planner={'plan_on_start': False})
    planner, oscillator, plant = nodes
    try:
        names = tuple(planner.model.actuator_names)
        assert len(names) == 35 and names == tuple(f'joint_{k}' for k in range(1, 36))
        assert oscillator.diagnostics()[2]['model'] == 'link_chain'
        assert oscillator.diagnostics()[2]['model_joints'] == 35
        stats = plant.statistics()
        assert stats['model'] == 'link_chain' and stats['joints'] == 35
        assert plant.get_parameter('link_chain.n_links').value == 36
        # The same resolution as the CLI's loader (nominal_speed follows speed).
        ref = load_scenario(leech36).model
        np.testing.assert_array_equal(planner.model.J, ref.J)
        np.testing.assert_array_equal(plant._cfg.bundle.bilinear.J, ref.J)
    finally:
        for node in nodes:
            node.destroy_node()


def nonlinear_shape_speed(path, gait, periods=10):
    """Average x-speed of ``gait`` imposed on the scenario's nonlinear plant (offline)."""
    scenario = load_scenario(path)
    run = simulate.simulate(scenario.bundle.nonlinear, gait, periods=periods, mode='shape')
    return float(run.average_velocity()[0])


def test_the_36_link_closed_loop_swims_with_35_joints(ros_context, leech36):
    rate = 200.0
    nodes = _nodes(ros_context, leech36, planner={'use_sim_time': True},
                   oscillator={'use_sim_time': True, 'transition_time': 0.5, 'rate_hz': rate,
                               'regulator.enabled': False},     # open loop: the model's speed
                   plant={'dynamics': 'nonlinear', 'input_mode': 'shape', 'publish_rate': rate,
                          'publish_clock': True, 'real_time_factor': 0.0})
    h = NodeHarness(ros_context, nodes)
    planner, oscillator, plant = nodes
    try:
        odom = h.subscribe('odom', Odometry, STREAM_SUB_QOS)
        states = h.subscribe('joint_states', JointState, STREAM_SUB_QOS)
        commands = h.subscribe('joint_commands', JointState, STREAM_SUB_QOS)

        def t(msg):
            return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec

        assert h.spin_until(lambda: odom and t(odom[-1]) > 4.0, 240.0), (
            plant.statistics(), oscillator.counters)
        assert planner.gait is not None and len(planner.gait.joint_names) == 35
        assert len(commands[-1].name) == 35 and len(states[-1].name) == 35
        stats = plant.statistics()
        assert stats['commands_accepted'] > 100, stats
        assert all(v == 0 for k, v in stats.items() if k.startswith('dropped_')), stats
        # Average x-speed over whole periods from 2.5 s (the fade-in, 0.5 s, and the plant's
        # engage, 0.5 s, are over), against the same gait imposed on the nonlinear plant
        # offline: measured -0.1205 against -0.1202 m/s at 200 Hz (the command stream's
        # reconstruction costs 0.2 %), so 2 % is a margin, not a fit.  The head-first
        # direction (negative x) is the leech's; odom is REP 103 (base_link x from tail to
        # head at the start), turned back into the model's axes by models/base_link.py.
        period = planner.gait.period
        ts = np.array([t(m) for m in odom])
        xs = np.array([m.pose.pose.position.x for m in odom])
        ys = np.array([m.pose.pose.position.y for m in odom])
        t0 = 2.5
        t1 = t0 + period * int((ts[-1] - t0) / period)
        forward = (np.interp(t1, ts, xs) - np.interp(t0, ts, xs)) / (t1 - t0)
        left = (np.interp(t1, ts, ys) - np.interp(t0, ts, ys)) / (t1 - t0)
        speed, lateral, _ = base_link_axes(plant._cfg.bundle).model_from_twist(forward, left)
        reference = nonlinear_shape_speed(leech36, planner.gait)
        assert reference < -0.1
        assert speed == pytest.approx(reference, rel=0.02), (speed, reference)
        assert abs(lateral) < 0.05 * abs(speed), lateral
    finally:
        h.close()


def test_commands_of_another_model_are_refused_logged_counted(ros_context, leech36):
    """A plant on the 18-link leech drops 35-joint commands and integrates nothing of them."""
    plant = PlantSim(**node_arguments(ros_context, LEECH, overrides={
        'input_mode': 'shape', 'real_time_factor': 0.0, 'publish_clock': True}))
    h = NodeHarness(ros_context, [plant])
    try:
        diags = h.subscribe('/diagnostics', DiagnosticArray, 10)
        states = h.subscribe('joint_states', JointState, STREAM_SUB_QOS)
        pub = h.probe.create_publisher(JointState, 'joint_commands', 10)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)
        names = [f'joint_{k}' for k in range(1, 36)]
        for _ in range(5):
            pub.publish(JointState(name=names, position=[0.3] * 35))
        assert h.spin_until(lambda: plant.statistics()['dropped_wrong_joint_count'] == 5, 10.0)
        stats = plant.statistics()
        assert stats['commands_accepted'] == 0 and stats['joints'] == 17
        assert '35 joints named; the model' in stats['last_drop']
        # Other names, right count: refused too.
        pub.publish(JointState(name=[f'j{k}' for k in range(17)], position=[0.3] * 17))
        assert h.spin_until(lambda: plant.statistics()['dropped_unknown_joint'] == 1, 10.0)
        assert h.spin_until(lambda: any('another model' in d.status[0].message
                                        for d in diags), 5.0)
        assert h.spin_until(lambda: len(states) > 3, 10.0)
        assert np.all(np.abs(states[-1].position) < 1e-12)      # never simulated
    finally:
        h.close()


def test_gaits_of_another_model_are_refused_logged_counted(ros_context, leech36):
    """An oscillator on the 18-link leech refuses the 36-link planner's gait."""
    oscillator = CpgOscillator(**node_arguments(ros_context, LEECH))
    h = NodeHarness(ros_context, [oscillator])
    try:
        commands = h.subscribe('joint_commands', JointState, STREAM_SUB_QOS)
        gait = load_scenario(leech36).plan().gait
        pub = h.probe.create_publisher(JointTrajectory, 'gait', LATCHED_QOS)
        pub.publish(gait_to_trajectory(gait, 64))
        assert h.spin_until(lambda: oscillator.counters['gaits_received'] == 1, 10.0)
        counters = oscillator.counters
        assert counters['gaits_rejected'] == 1 and counters['gaits_model_mismatch'] == 1
        assert 'gait names 35 joints, not the 17 driven joints of the link_chain model' in \
            oscillator.last_rejection
        level, message, values = oscillator.diagnostics()
        assert 'another model' in message and values['gaits_model_mismatch'] == 1
        h.spin_for(0.3)
        assert oscillator.cpg is None and not commands           # nothing played
        # The 18-link gait is accepted.
        pub.publish(gait_to_trajectory(load_scenario(LEECH).plan().gait, 64))
        assert h.spin_until(lambda: oscillator.counters['gaits_accepted'] == 1, 10.0)
        assert h.spin_until(lambda: commands and len(commands[-1].name) == 17, 10.0)
    finally:
        h.close()


def test_a_changed_family_parameter_rebuilds_the_plant(ros_context):
    plant = PlantSim(**node_arguments(ros_context, LEECH, overrides={'real_time_factor': 0.0}))
    try:
        assert plant.statistics()['joints'] == 17
        assert plant.set_parameters([Parameter('link_chain.n_links', value=36)])[0].successful
        assert plant.statistics()['joints'] == 35
        result = plant.set_parameters([Parameter('link_chain.n_links', value=1)])[0]
        assert not result.successful and plant.statistics()['joints'] == 35
        for name, value in (('model', 'smr'), ('scenario', 'smr'), ('speed', -0.2)):
            result = plant.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful and 'read-only' in result.reason, name
    finally:
        plant.destroy_node()
