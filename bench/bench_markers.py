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
Cost of the body markers and the path against the plant's real-time capacity.

The nonlinear 18-link leech: one second of simulated time (1000 RK4 steps of 1 ms with the
compiled kernel, the node's default) against one second's publications of the body
MarkerArray at 30 Hz (``BodyMarkerWriter`` from ``link_positions`` of the state) and of a
nav_msgs/Path (100 or 300 poses, at 30 or 2 Hz), each serialized as the publisher does.
Prints one JSON object; a ``fraction`` is message time / plant time for the same
simulated second.

    .venv/bin/python bench/bench_markers.py
"""

import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import machine  # noqa: E402
import numpy as np  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rectifier_ros.core.simulate import PlantStepper  # noqa: E402
from rectifier_ros.nodes.markers import BodyMarkerWriter, PathTrail  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402

RATE = 30


def main():
    plant = load_scenario('leech').bundle.nonlinear
    gait = load_scenario('leech').plan(frequency=22.0).gait.scaled(amplitude_scale=0.25)
    u = np.ascontiguousarray(gait.sample(np.arange(1001) * 1e-3)['u'])
    stepper = PlantStepper(plant, 1e-3, compiled='auto')
    writer = BodyMarkerWriter()

    def plant_second():
        stepper.reset(plant.initial_state())
        t0 = time.perf_counter()
        for k in range(1000):
            stepper.step(u=u[k])
        return time.perf_counter() - t0

    def body_second():
        t0 = time.perf_counter()
        for k in range(RATE):
            theta, _, w, _ = plant.split(stepper.x)
            serialize_message(writer.write(plant.link_positions(theta, w), k * 33_000_000))
        return time.perf_counter() - t0

    def path_second(length, rate):
        trail = PathTrail(length)
        for k in range(length):
            trail.append(k * 33_000_000, 1e-3 * k, 0.0, 0.0)
        t0 = time.perf_counter()
        for k in range(rate):
            trail.append(k, 0.0, 0.0, 0.0)
            serialize_message(trail.message())
        return time.perf_counter() - t0

    def median(fn, *args):
        fn(*args)
        return statistics.median(fn(*args) for _ in range(5))

    p = median(plant_second)
    out = {'machine': machine(), 'plant_second_s': p, 'plant_real_time_factor': 1.0 / p}
    body = median(body_second)
    out['body_30hz'] = {'per_publication_ms': 1e3 * body / RATE, 'fraction': body / p}
    for length, rate in ((300, 30), (100, 30), (100, 2)):
        t = median(path_second, length, rate)
        out[f'path_{length}_at_{rate}hz'] = {'per_publication_ms': 1e3 * t / rate,
                                             'fraction': t / p}
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
