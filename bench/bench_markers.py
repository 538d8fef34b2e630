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
Cost of the body markers and the paths against the plant's real-time capacity.

The nonlinear 18-link leech.  ``messages``: one second of simulated time (1000 RK4 steps of
1 ms with the compiled kernel, the node's default) against one second's publications of
the body MarkerArray at 30 Hz and of a nav_msgs/Path (100 or 300 poses, at 30 or 2 Hz)
through a real publisher, in two forms in the same run: ``objects`` (message objects:
``BodyMarkerWriter`` / ``PathTrail``, which rclpy converts field by field) and ``bytes``
(what plant_sim publishes: ``MarkerStream`` / ``PathStream`` bytes written in place).
A ``fraction`` is message time / plant time for the same simulated second.  ``node``: the
plant_sim node in process at real_time_factor 0 for ``NODE_SECONDS`` simulated seconds:
its CPU time (thread time: the executor, the plant and every publication) per simulated
second with the display off, with body markers, path and head_path all at 30 Hz (100
poses), and with the defaults (markers 30 Hz, paths 5 Hz), in ``PAIRS`` alternating
triples; ``cost`` = the median of on / off - 1, and the
CPU time inside ``PlantDisplay.update`` (all it does) per simulated second, over the
node's CPU time without display and over the plant's second above.

    .venv/bin/python bench/bench_markers.py
"""

import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import check_local_dds, machine  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rectifier_ros.core.stepper import PlantStepper  # noqa: E402
from rectifier_ros.models.body_points import ChainPoints  # noqa: E402
from rectifier_ros.nodes.markers import body_markers, BodyMarkerWriter  # noqa: E402
from rectifier_ros.nodes.markers import MarkerStream, PathStream, PathTrail  # noqa: E402
from rectifier_ros.nodes.plant_sim import PlantSim  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

RATE = 30
NODE_SECONDS = 1.0
PAIRS = 9


def median(fn, *args):
    fn(*args)
    return statistics.median(fn(*args) for _ in range(5))


def messages(node, plant, stepper):
    """Per-publication times and fractions of the plant's second, objects and bytes."""
    body_pub = node.create_publisher(MarkerArray, 'bench_body', 10)
    path_pub = node.create_publisher(Path, 'bench_path', 10)
    chain = plant.chain

    def body_objects():
        writer = BodyMarkerWriter()
        t0 = time.perf_counter()
        for k in range(RATE):
            theta, _, w, _ = plant.split(stepper.x)
            body_pub.publish(writer.write(chain.link_positions(theta, w), k * 33_000_000))
        return time.perf_counter() - t0

    stream = MarkerStream(body_markers(chain.link_positions(plant.eta), 0))
    fk = ChainPoints(chain)

    def body_bytes():
        t0 = time.perf_counter()
        for k in range(RATE):
            theta, _, w, _ = plant.split(stepper.x)
            xyz = fk(theta, w)
            positions = np.zeros((2, 3))
            positions[1] = xyz[0]
            body_pub.publish(stream.write(xyz, positions, k * 33_000_000))
        return time.perf_counter() - t0

    def path_second(kind, length, rate):
        trail = (PathTrail if kind == 'objects' else PathStream)(length)
        for k in range(length):
            trail.append(k * 33_000_000, 1e-3 * k, 0.0, 0.0)
        send = trail.message if kind == 'objects' else trail.payload
        t0 = time.perf_counter()
        for k in range(rate):
            trail.append(k, 0.0, 0.0, 0.0)
            path_pub.publish(send())
        return time.perf_counter() - t0

    out = {}
    for kind, fn in (('objects', body_objects), ('bytes', body_bytes)):
        out[f'body_30hz_{kind}'] = median(fn)
    for length, rate in ((300, 30), (100, 30), (100, 2)):
        for kind in ('objects', 'bytes'):
            out[f'path_{length}_at_{rate}hz_{kind}'] = median(path_second, kind, length, rate)
    return out, {'body': 30, 'path_300': 30, 'path_100_at_30': 30}


def node_cpu(context, display):
    """CPU seconds per simulated second of plant_sim (nonlinear leech, rtf 0) with ``display``."""
    bundle = load_scenario('leech').bundle
    params = {'dynamics': 'nonlinear', 'real_time_factor': 0.0, 'publish_clock': True,
              'scenario': 'leech', **display}
    node = PlantSim(bundle_loader=lambda name: bundle, context=context,
                    parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    update, spent = node._display.update, [0.0]

    def timed_update(*args):
        c = time.thread_time()
        update(*args)
        spent[0] += time.thread_time() - c
    node._display.update = timed_update
    try:
        while node.statistics()['time'] < 0.3:             # warm-up
            executor.spin_once(timeout_sec=0.01)
        t0, c0, spent[0] = node._stepper.t, time.thread_time(), 0.0
        while node._stepper.t - t0 < NODE_SECONDS:
            executor.spin_once(timeout_sec=0.01)
        sim = node._stepper.t - t0
        return (time.thread_time() - c0) / sim, spent[0] / sim
    finally:
        executor.shutdown()
        node.destroy_node()


def main():
    check_local_dds()
    scenario = load_scenario('leech')
    plant = scenario.bundle.nonlinear
    gait = scenario.plan(frequency=22.0).gait.scaled(amplitude_scale=0.25)
    u = np.ascontiguousarray(gait.sample(np.arange(1001) * 1e-3)['u'])
    stepper = PlantStepper(plant, 1e-3, compiled='auto')

    def plant_second():
        stepper.reset(plant.initial_state())
        t0 = time.perf_counter()
        for k in range(1000):
            stepper.step(u=u[k])
        return time.perf_counter() - t0

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('bench_markers', context=context)
        p = median(plant_second)
        out = {'machine': machine(), 'plant_second_s': p, 'plant_real_time_factor': 1.0 / p}
        times, _ = messages(node, plant, stepper)
        for key, t in times.items():
            rate = 2 if key.startswith('path_100_at_2hz') else RATE
            out[key] = {'per_publication_ms': 1e3 * t / rate, 'fraction': t / p}
        node.destroy_node()
        off = {'marker_rate': 0.0, 'path_rate': 0.0}
        on = {'marker_rate': 30.0, 'path_rate': 30.0, 'path_length': 100}
        defaults = {'marker_rate': 30.0, 'path_rate': 5.0, 'path_length': 100}
        runs = [(node_cpu(context, off)[0], node_cpu(context, on), node_cpu(context, defaults))
                for _ in range(PAIRS)]
        base = statistics.median(a for a, _, _ in runs)
        out['node'] = {'cpu_s_per_sim_s_off': [a for a, _, _ in runs]}
        for label, k in (('all_30hz', 1), ('defaults', 2)):
            display = statistics.median(r[k][1] for r in runs)
            out['node'][label] = {
                'cpu_s_per_sim_s': [r[k][0] for r in runs],
                'display_cpu_s_per_sim_s': [r[k][1] for r in runs],
                'cost': statistics.median(r[k][0] / r[0] - 1.0 for r in runs),
                'display_over_node_off': display / base,
                'display_over_plant_second': display / p}
    finally:
        rclpy.shutdown(context=context)
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
