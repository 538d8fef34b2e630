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
One model across processes: three node processes on one 36-link params file swim.

The nodes run as ``ros2 run`` would start them (``NodeProcess``, wall clock, the plant in
real time), each given only the params file and its own node options.  The body moves
head first with 35 joints, and the plant drops no command.
"""

import os
from pathlib import Path
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rectifier_ros.nodes.ros_util import STREAM_SUB_QOS
from rectifier_ros.testing.harness import SpinningNode
from rectifier_ros.testing.processes import ProcessGroup
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parent.parent
LEECH = ROOT / 'config' / 'leech.yaml'
#: Wall-clock bound of the whole run (s): start-up of three processes on two shared cores.
TIMEOUT = 120.0
#: Length (s, odom stamps) of the window the speed is measured over.
WINDOW = 3.0


@pytest.fixture
def leech36(tmp_path):
    """config/leech.yaml with 36 links instead of 18 (35 joints)."""
    text = LEECH.read_text(encoding='utf-8')
    assert text.count('n_links: 18') == 1
    path = tmp_path / 'leech36.yaml'
    path.write_text(text.replace('n_links: 18', 'n_links: 36'), encoding='utf-8')
    return path


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_three_processes_on_a_36_link_params_file_swim_with_35_joints(leech36, tmp_path):
    ns = f'/one_model_{os.getpid()}'
    rate = 200.0
    probe = SpinningNode('one_model_probe', namespace=ns)
    odom, states, commands, diags = [], [], [], []
    probe.node.create_subscription(Odometry, 'odom', odom.append, STREAM_SUB_QOS)
    probe.node.create_subscription(JointState, 'joint_states', states.append, STREAM_SUB_QOS)
    probe.node.create_subscription(JointState, 'joint_commands', commands.append,
                                   STREAM_SUB_QOS)
    probe.node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 50)
    probe.start()
    group = ProcessGroup(root=ROOT, log_dir=tmp_path)
    try:
        group.start('plant_sim', {'dynamics': 'nonlinear', 'input_mode': 'shape',
                                  'publish_rate': rate}, ns, params_file=leech36)
        group.start('cpg_oscillator', {'rate_hz': rate, 'transition_time': 0.5}, ns,
                    params_file=leech36)
        group.start('gait_planner', {}, ns, params_file=leech36)
        deadline = time.monotonic() + TIMEOUT
        first = None
        while time.monotonic() < deadline:
            dead = [p for p in group.procs if not p.alive]
            assert not dead, '\n'.join(p.text(3000) for p in dead)
            if first is None and commands:
                first = _stamp(commands[0])
            # The fade-in (0.5 s) and the engage (0.5 s), then the window.
            if first is not None and odom and _stamp(odom[-1]) > first + 1.5 + WINDOW:
                break
            time.sleep(0.1)
        else:
            pytest.fail('no motion within the bound: ' + '\n'.join(
                p.text(2000) for p in group.procs))
        snapshot = list(odom)
        assert len(commands[-1].name) == 35 and len(states[-1].name) == 35
        assert list(states[-1].name) == [f'joint_{k}' for k in range(1, 36)]
        ts = np.array([_stamp(m) for m in snapshot])
        xs = np.array([m.pose.pose.position.x for m in snapshot])
        t1 = ts[-1]
        t0 = t1 - WINDOW
        speed = (np.interp(t1, ts, xs) - np.interp(t0, ts, xs)) / WINDOW
        # In one process this gait swims at 0.1205 m/s along odom +x (test_one_model.py: the
        # model's -0.1205, head first; odom x is base_link's forward axis at the start);
        # across processes a descheduled node stalls the stream now and then (the plant
        # holds its shape), so the bound asks for half of that: the body swims, head first.
        # A plant on another model than the commands does not move at all.
        print(f'36-link processes: speed {speed:.4f} m/s over {WINDOW} s')
        assert speed > 0.06, speed
        plant = [s for d in diags for s in d.status
                 if s.hardware_id == f'{ns}/plant_sim']
        assert plant, 'no plant diagnostics'
        values = {kv.key: kv.value for kv in plant[-1].values}
        assert values['joints'] == '35' and values['model'] == 'link_chain', values
        assert int(values['commands_accepted']) > 0, values
        assert all(v == '0' for k, v in values.items() if k.startswith('dropped_')), values
    finally:
        group.stop_all(timeout=10.0)
        probe.close()
