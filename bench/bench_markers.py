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

The nonlinear 18-link leech.  Every figure is thread CPU time (``time.thread_time``), so
that other processes on a loaded machine do not count; every ratio is taken between
figures of the same process and the same round.  ``plant``: one second of simulated time
of the bare stepper (1000 RK4 steps of 1 ms with the compiled kernel, the node's
default).  ``messages``: one second's publications of the body MarkerArray at 30 Hz and of
a nav_msgs/Path (100 or 300 poses, at 30 or 2 Hz) through a real publisher, in two forms:
``objects`` (one message object reused and updated in place, ``BodyMarkerWriter`` /
``PathTrail``, which rclpy serializes field by field on publish) and ``bytes`` (what
plant_sim publishes: ``MarkerStream`` / ``PathStream`` CDR bytes written in place); a
``fraction`` is message time / plant time.  ``node``: ``ROUNDS`` rounds, each of a plant
second and then the plant_sim node in process at real_time_factor 0 for
``NODE_SECONDS`` simulated seconds with the display off, with body markers, path and
head_path all at 30 Hz (100 poses), and with the defaults (markers 30 Hz, paths 5 Hz):
the node's CPU time per simulated second (the executor, the plant and every
publication), ``cost`` = on / off - 1, and the CPU time inside ``PlantDisplay.update``
(all the display does) per simulated second over the round's plant second (the target:
under 10 %) and over the node's CPU time with the display off; medians over the rounds.
The display figures include the timing of each update call (two ``thread_time`` calls,
``timer_s_per_sim_s``: measured on an empty call, not subtracted).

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
ROUNDS = 7
#: State publications per simulated second (plant_sim's default publish rate).
UPDATES = 100


def median(fn, *args, repeat=5):
    fn(*args)
    return statistics.median(fn(*args) for _ in range(repeat))


def messages(node, plant, stepper):
    """Per-publication times and fractions of the plant's second, objects and bytes."""
    body_pub = node.create_publisher(MarkerArray, 'bench_body', 10)
    path_pub = node.create_publisher(Path, 'bench_path', 10)
    chain = plant.chain

    writer = BodyMarkerWriter()

    def body_objects():
        t0 = time.thread_time()
        for k in range(RATE):
            theta, _, w, _ = plant.split(stepper.x)
            body_pub.publish(writer.write(chain.link_positions(theta, w), k * 33_000_000))
        return time.thread_time() - t0

    stream = MarkerStream(body_markers(chain.link_positions(plant.eta), 0))
    fk = ChainPoints(chain, out=stream.points)

    def body_bytes():
        t0 = time.thread_time()
        for k in range(RATE):
            theta, _, w, _ = plant.split(stepper.x)
            stream.positions[1] = fk(theta, w)[0]
            body_pub.publish(stream.payload(k * 33_000_000))
        return time.thread_time() - t0

    def path_second(kind, length, rate):
        trail = (PathTrail if kind == 'objects' else PathStream)(length)
        for k in range(length):
            trail.append(k * 33_000_000, 1e-3 * k, 0.0, 0.0)
        send = trail.message if kind == 'objects' else trail.payload
        t0 = time.thread_time()
        for k in range(rate):
            trail.append(k, 0.0, 0.0, 0.0)
            path_pub.publish(send())
        return time.thread_time() - t0

    out = {}
    for kind, fn in (('objects', body_objects), ('bytes', body_bytes)):
        out[f'body_30hz_{kind}'] = median(fn)
    for length, rate in ((300, 30), (100, 30), (100, 2)):
        for kind in ('objects', 'bytes'):
            out[f'path_{length}_at_{rate}hz_{kind}'] = median(
                path_second, kind, length, rate, repeat=3 if kind == 'objects' else 5)
    return out


def node_cpu(context, display):
    """CPU seconds per simulated second of plant_sim (nonlinear leech, rtf 0) with ``display``."""
    bundle = load_scenario('leech').bundle
    params = {'dynamics': 'nonlinear', 'real_time_factor': 0.0, 'publish_clock': True,
              'scenario': 'leech', **display}
    node = PlantSim(bundle_loader=lambda name: bundle, context=context,
                    parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    update, spent, calls = node._display.update, [0.0], [0]

    def timed_update(*args):
        c = time.thread_time()
        update(*args)
        spent[0] += time.thread_time() - c
        calls[0] += 1
    node._display.update = timed_update
    try:
        while node.statistics()['time'] < 0.3:             # warm-up
            executor.spin_once(timeout_sec=0.01)
        t0, c0, spent[0], calls[0] = node._stepper.t, time.thread_time(), 0.0, 0
        while node._stepper.t - t0 < NODE_SECONDS:
            executor.spin_once(timeout_sec=0.01)
        sim = node._stepper.t - t0
        if calls[0] < UPDATES * NODE_SECONDS * 0.9:
            raise RuntimeError(f'{calls[0]} display updates in {sim} simulated s')
        return (time.thread_time() - c0) / sim, spent[0] / sim
    finally:
        executor.shutdown()
        node.destroy_node()


def timer_cost():
    """CPU seconds of the timing of ``UPDATES`` empty calls (what node_cpu adds per sim s)."""
    def empty(*args):
        return None

    def timed():
        spent = 0.0
        for _ in range(UPDATES):
            c = time.thread_time()
            empty()
            spent += time.thread_time() - c
        return spent
    return median(timed)


def main():
    check_local_dds()
    scenario = load_scenario('leech')
    plant = scenario.bundle.nonlinear
    gait = scenario.plan(frequency=22.0).gait.scaled(amplitude_scale=0.25)
    u = np.ascontiguousarray(gait.sample(np.arange(1001) * 1e-3)['u'])
    stepper = PlantStepper(plant, 1e-3, compiled='auto')

    def plant_second():
        stepper.reset(plant.initial_state())
        t0 = time.thread_time()
        for k in range(1000):
            stepper.step(u=u[k])
        return time.thread_time() - t0

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('bench_markers', context=context)
        p = median(plant_second)
        out = {'machine': machine(), 'plant_second_s': p, 'plant_real_time_factor': 1.0 / p,
               'timer_s_per_sim_s': timer_cost()}
        for key, t in messages(node, plant, stepper).items():
            rate = 2 if key.startswith('path_100_at_2hz') else RATE
            out[key] = {'per_publication_ms': 1e3 * t / rate, 'fraction': t / p}
        node.destroy_node()
        off = {'marker_rate': 0.0, 'path_rate': 0.0}
        on = {'marker_rate': 30.0, 'path_rate': 30.0, 'path_length': 100}
        defaults = {'marker_rate': 30.0, 'path_rate': 5.0, 'path_length': 100}
        runs = []
        for _ in range(ROUNDS):
            second = median(plant_second, repeat=3)
            runs.append((second, node_cpu(context, off)[0], node_cpu(context, on),
                         node_cpu(context, defaults)))
        out['node'] = {'plant_second_s': [r[0] for r in runs],
                       'cpu_s_per_sim_s_off': [r[1] for r in runs]}
        for label, k in (('all_30hz', 2), ('defaults', 3)):
            out['node'][label] = {
                'cpu_s_per_sim_s': [r[k][0] for r in runs],
                'display_cpu_s_per_sim_s': [r[k][1] for r in runs],
                'cost': statistics.median(r[k][0] / r[1] - 1.0 for r in runs),
                'display_over_node_off': statistics.median(r[k][1] / r[1] for r in runs),
                'display_over_plant_second': statistics.median(r[k][1] / r[0] for r in runs),
                'display_over_plant_second_range': [min(r[k][1] / r[0] for r in runs),
                                                    max(r[k][1] / r[0] for r in runs)]}
        out['machine']['load_average_end'] = [round(x, 2) for x in os.getloadavg()]
    finally:
        rclpy.shutdown(context=context)
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
