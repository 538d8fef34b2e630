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
Soak of the three nodes as a user starts them: one params file, separate processes, cmd_vel.

``gait_planner``, ``cpg_oscillator`` and ``plant_sim`` (nonlinear leech, shape input, wall
clock) run as ``python -m rectifier_ros.nodes.<node> --ros-args --params-file FILE`` in a
namespace of their own, FILE being config/leech.yaml's block plus one block per node.  A
monitor node in this process publishes ``cmd_vel`` (geometry_msgs/TwistStamped, twice a
second, as a teleoperation node would) with a target that changes every ``--period`` s:
each cycle visits every target of ``--targets`` once, in a seeded random order, so every
pair of targets follows each other in the long run.  The default targets span what the
loop accepts: the ``cmd_vel_deadband`` floor (±1e-3 m/s, a 40 s period), the scenario
speed, either direction, and up to ±0.7 m/s (93 rad/s, below the plant's limit of half the
servo bandwidth, 100 rad/s, which the shape-mode plant applies to its estimate of the
stream's frequency).

Recorded, over the whole run (header stamps, i.e. the publishers' clocks, unless noted):

* non-finite values in ``joint_commands`` or ``odom``; the plant's ``divergences`` /
  ``recoveries`` counters and ``fault`` from ``/diagnostics``;
* odometry gaps and command-stream stalls (stamp gaps; counts above 0.1 / 0.25 / 0.5 /
  1 s, the largest, and each one above 0.25 s with its time);
* plan failures: the planner's ``plan_failures`` counter, and every window whose target
  the planner had not planned for (``speed_target`` on its ``/diagnostics``) by the
  window's end; streams the plant refused (``stream_refusal``) and whether the planned
  frequency was above the plant's published limit (refusal expected) or not;
* RSS of every node every window (psutil), with its least-squares growth after
  ``--warmup`` s;
* the load average and the nodes' CPU time.

At the end every node gets SIGINT and must exit 0.  The JSON result (rewritten after every
window, so a crash leaves the figures so far) goes to ``--out``; a one-line summary per
``--summary-every`` windows and a final summary go to stdout.  Run it from a checkout::

    . scripts/env.sh && nohup .venv/bin/python bench/bench_soak.py --duration 3600
        --out /tmp/soak/soak.json --log-dir /tmp/soak/logs > /tmp/soak/soak.txt 2>&1 &

(one line).

``cmd_vel``'s convention: ``model`` (``linear.x`` is the model's signed ``speed``) or
``rep103`` (``linear.x`` forward, tail -> head: for the leech, whose base_link +x points
opposite the model's first axis, ``-speed``); ``auto`` picks ``rep103`` when the package
has ``rectifier_ros.models.base_link``.  The first window checks the choice against the
planner's ``speed_target`` and stops the run if it disagrees.
"""

import argparse
import importlib.util
import json
import math
import os
from pathlib import Path
import random
import signal
import tempfile
import time

from common import check_local_dds, machine, ROOT
import numpy as np
import yaml

#: Stamp gaps (s) counted separately.
GAP_THRESHOLDS = (0.1, 0.25, 0.5, 1.0)
#: Gaps at least this long (s) are listed one by one (at most ``MAX_LISTED``).
LISTED_GAP = 0.25
MAX_LISTED = 500
DEFAULT_TARGETS = (-0.157, -0.001, -0.05, -0.3, -0.5, -0.6, -0.7, 0.001, 0.157, 0.5, 0.6, 0.7)
NODES = ('gait_planner', 'cpg_oscillator', 'plant_sim')
#: Parameters of each node on top of the scenario block (what a user's file would hold).
NODE_BLOCKS = {
    'gait_planner': {'cmd_vel_stamped': True},
    'cpg_oscillator': {'rate_hz': 100.0},
    'plant_sim': {'dynamics': 'nonlinear', 'input_mode': 'shape', 'publish_clock': False,
                  'real_time_factor': 1.0, 'publish_rate': 100.0},
}


def params_file(directory):
    """Write the soak's params file (config/leech.yaml + one block per node); return it."""
    with open(Path(ROOT) / 'config' / 'leech.yaml') as f:
        scenario = yaml.safe_load(f)
    doc = dict(scenario)
    for node, values in NODE_BLOCKS.items():
        doc[f'/**/{node}'] = {'ros__parameters': dict(values)}
    path = Path(directory) / 'soak_params.yaml'
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def cmd_vel_convention(name):
    """Resolve ``auto`` to ``rep103`` or ``model`` (see the module docstring)."""
    if name != 'auto':
        return name
    found = importlib.util.find_spec('rectifier_ros.models.base_link') is not None
    return 'rep103' if found else 'model'


def cmd_vel_linear_x(speed, convention):
    """``linear.x`` that commands the leech's model speed ``speed``."""
    return -speed if convention == 'rep103' else speed


class Gaps:
    """Stamp gaps of one stream, kept as running figures (no history of the stream)."""

    def __init__(self):
        """Start empty."""
        self.last = None
        self.count = 0
        self.max = 0.0
        self.window_max = 0.0
        self.over = dict.fromkeys(GAP_THRESHOLDS, 0)
        self.listed = []
        self.backwards = 0

    def add(self, stamp, wall):
        """Record a message stamped ``stamp`` (s), received at ``wall`` (s since the start)."""
        self.count += 1
        if self.last is not None:
            gap = stamp - self.last
            if gap < 0:
                self.backwards += 1
            self.max = max(self.max, gap)
            self.window_max = max(self.window_max, gap)
            for t in GAP_THRESHOLDS:
                if gap > t:
                    self.over[t] += 1
            if gap >= LISTED_GAP and len(self.listed) < MAX_LISTED:
                self.listed.append({'at_s': round(wall, 3), 'gap_s': round(gap, 4)})
        self.last = stamp

    def take_window(self):
        """Largest gap since the last call (s)."""
        out, self.window_max = self.window_max, 0.0
        return out

    def figures(self):
        """JSON-able summary."""
        return {'messages': self.count, 'max_gap_s': round(self.max, 4),
                'gaps_over_s': {str(t): n for t, n in self.over.items()},
                'stamps_backwards': self.backwards, 'listed': self.listed}


class SoakMonitor:
    """The monitor node: publishes cmd_vel, records the loop's topics and diagnostics."""

    def __init__(self, namespace, duration):
        """Create the node in its own context; start its spin thread."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import TwistStamped
        from nav_msgs.msg import Odometry
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rectifier_ros.testing.harness import SpinningNode
        from sensor_msgs.msg import JointState
        record = QoSProfile(depth=500, history=HistoryPolicy.KEEP_LAST,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
        self.namespace = namespace
        self.t0 = time.monotonic()
        self.spinner = SpinningNode('soak_monitor', namespace=namespace,
                                    executor=EventsExecutor, period=0.05)
        node = self.spinner.node
        self.node = node
        self.commands, self.odom_gaps = Gaps(), Gaps()
        self.nonfinite = {'joint_commands': 0, 'odom': 0}
        self.nonfinite_first = {}
        capacity = int(duration * 110) + 10_000
        self.odom = np.zeros((capacity, 3))      # stamp, x, y
        self.n_odom = 0
        self.diag = {}                           # node name -> last values
        self.levels = {}                         # node name -> (level, message)
        self.level_changes = []
        self._twist = TwistStamped
        self.cmd_pub = node.create_publisher(TwistStamped, 'cmd_vel', 10)
        node.create_subscription(JointState, 'joint_commands', self._on_commands, record)
        node.create_subscription(Odometry, 'odom', self._on_odom, record)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 100)
        self.spinner.start()

    def wall(self):
        """Seconds since the monitor started (monotonic)."""
        return time.monotonic() - self.t0

    @staticmethod
    def _seconds(header):
        return header.stamp.sec + 1e-9 * header.stamp.nanosec

    def _on_commands(self, msg):
        if not (all(map(math.isfinite, msg.position)) and all(map(math.isfinite, msg.velocity))):
            self.nonfinite['joint_commands'] += 1
            self.nonfinite_first.setdefault('joint_commands', round(self.wall(), 3))
        self.commands.add(self._seconds(msg.header), self.wall())

    def _on_odom(self, msg):
        p = msg.pose.pose.position
        t = self._seconds(msg.header)
        if not all(map(math.isfinite, (p.x, p.y, msg.twist.twist.linear.x))):
            self.nonfinite['odom'] += 1
            self.nonfinite_first.setdefault('odom', round(self.wall(), 3))
        self.odom_gaps.add(t, self.wall())
        if self.n_odom < len(self.odom):
            self.odom[self.n_odom] = (t, p.x, p.y)
            self.n_odom += 1

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if not status.hardware_id.startswith(self.namespace + '/'):
                continue
            name = status.hardware_id.rsplit('/', 1)[1]
            values = {kv.key: kv.value for kv in status.values}
            self.diag[name] = values
            state = (int.from_bytes(status.level, 'little')
                     if isinstance(status.level, bytes) else int(status.level), status.message)
            if self.levels.get(name) != state:
                self.levels[name] = state
                if len(self.level_changes) < 2000:
                    self.level_changes.append({'at_s': round(self.wall(), 3), 'node': name,
                                               'level': state[0], 'message': state[1][:300]})

    def publish_cmd_vel(self, linear_x):
        """Publish one TwistStamped with ``linear.x`` (base_link frame, stamped now)."""
        msg = self._twist()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.header.frame_id = 'base_link'
        msg.twist.linear.x = float(linear_x)
        self.cmd_pub.publish(msg)

    def speed_since(self, stamp0):
        """
        Mean velocity along odom's x and mean speed (net displacement / time) since ``stamp0``.

        (m/s, or Nones.)  The leech's heading is unactuated and drifts over an hour, so
        the x velocity changes sign with it; the speed does not.
        """
        rows = self.odom[:self.n_odom]
        rows = rows[rows[:, 0] >= stamp0]
        if len(rows) < 10 or rows[-1, 0] - rows[0, 0] <= 0:
            return None, None
        dt = rows[-1, 0] - rows[0, 0]
        dx, dy = rows[-1, 1] - rows[0, 1], rows[-1, 2] - rows[0, 2]
        return float(dx / dt), float(math.hypot(dx, dy) / dt)

    def close(self):
        """Shut the monitor's context down."""
        self.spinner.close()


def _float(values, key):
    try:
        return float(values[key])
    except (KeyError, TypeError, ValueError):
        return None


def _int(values, key):
    value = _float(values, key)
    return None if value is None else int(value)


def rss_growth(times, series):
    """Least-squares slope (MB per hour) and last - first (MB) of an RSS series."""
    if len(series) < 3:
        return None
    t = np.asarray(times, dtype=float) / 3600.0
    y = np.asarray(series, dtype=float)
    slope = float(np.polyfit(t, y, 1)[0])
    return {'first_mb': round(float(y[0]), 2), 'last_mb': round(float(y[-1]), 2),
            'max_mb': round(float(y.max()), 2), 'growth_mb': round(float(y[-1] - y[0]), 2),
            'slope_mb_per_h': round(slope, 3)}


def _window_row(mon, procs, k, target, start, stamp0, cpu0):
    planner = mon.diag.get('gait_planner', {})
    plant = mon.diag.get('plant_sim', {})
    osc = mon.diag.get('cpg_oscillator', {})
    planned = _float(planner, 'speed_target')
    frequency = _float(planner, 'frequency')
    limit = _float(plant, 'stream_frequency_max')
    refusal = plant.get('stream_refusal') or ''
    row = {
        'window': k, 'start_s': round(start, 2), 'target': target,
        'planned_speed_target': planned,
        'planned': planned is not None and abs(planned - target) <= 1e-9 * max(1.0, abs(target)),
        'planner_last_outcome': planner.get('last_outcome'),
        'planned_frequency': frequency,
        'plant_stream_frequency': _float(plant, 'stream_frequency'),
        'plant_refusal': refusal or None,
        'refusal_expected': (frequency is not None and limit is not None and frequency > limit),
        'speed_odom': None, 'speed_odom_abs': None,
        'commands_max_gap_s': round(mon.commands.take_window(), 4),
        'odom_max_gap_s': round(mon.odom_gaps.take_window(), 4),
        'plant_rtf': _float(plant, 'real_time_factor_achieved'),
        'plant_overruns': _int(plant, 'commands_overruns'),
        'plant_divergences': _int(plant, 'commands_divergences'),
        'plant_recoveries': _int(plant, 'commands_recoveries'),
        'plant_fault': plant.get('fault') or None,
        'oscillator_watchdog': osc.get('watchdog'),
        'load_1min': round(os.getloadavg()[0], 2),
    }
    row['speed_odom'], row['speed_odom_abs'] = mon.speed_since(stamp0)
    for name, proc in procs.items():
        row[f'rss_mb_{name}'] = proc.rss_mb()
        cpu = proc.cpu_seconds()
        row[f'cpu_share_{name}'] = (None if cpu is None or cpu0.get(name) is None else
                                    round((cpu - cpu0[name]) / max(mon.wall() - start, 1e-9), 3))
        cpu0[name] = cpu
    return row


def summarize(rows, mon, procs, opts, exits, info):
    """Return the JSON result of the run so far."""
    after = [r for r in rows if r['start_s'] >= opts.warmup]
    rss = {}
    for name in procs:
        pts = [(r['start_s'], r[f'rss_mb_{name}']) for r in after
               if r.get(f'rss_mb_{name}') is not None]
        rss[name] = rss_growth([p[0] for p in pts], [p[1] for p in pts])
    last_plant = mon.diag.get('plant_sim', {})
    last_planner = mon.diag.get('gait_planner', {})
    not_planned = [r for r in rows if not r['planned']]
    refused = [r for r in rows if r['plant_refusal']]
    loads = [r['load_1min'] for r in rows]
    return {
        'machine': info, 'options': vars(opts), 'node_params': NODE_BLOCKS,
        'windows_done': len(rows), 'elapsed_s': round(mon.wall(), 1),
        'nonfinite_messages': mon.nonfinite, 'nonfinite_first_at_s': mon.nonfinite_first,
        'plant_divergences': _int(last_plant, 'commands_divergences'),
        'plant_recoveries': _int(last_plant, 'commands_recoveries'),
        'plant_fault_windows': sum(bool(r['plant_fault']) for r in rows),
        'planner_plan_failures': _int(last_planner, 'plan_failures'),
        'planner_plans_served': _int(last_planner, 'plans_served'),
        'windows_not_planned': len(not_planned),
        'not_planned': [{k: r[k] for k in ('window', 'target', 'planned_speed_target',
                                           'planner_last_outcome')} for r in not_planned][:50],
        'windows_refused_by_plant': len(refused),
        'refusals_unexpected': sum(not r['refusal_expected'] for r in refused),
        'commands': mon.commands.figures(), 'odom': mon.odom_gaps.figures(),
        'rss_after_warmup': rss,
        'load_1min': ({'min': min(loads), 'median': float(np.median(loads)), 'max': max(loads)}
                      if loads else None),
        'level_changes': mon.level_changes[:300],
        'exits': exits, 'windows': rows,
    }


def run(opts):
    """Start the loop, drive cmd_vel, record; return the JSON result."""
    from rectifier_ros.testing.processes import ProcessGroup
    convention = cmd_vel_convention(opts.cmd_vel_convention)
    out_dir = Path(opts.out).resolve().parent
    out_dir.mkdir(parents=True, exist_ok=True)
    log_dir = Path(opts.log_dir) if opts.log_dir else Path(tempfile.mkdtemp(prefix='soak_'))
    log_dir.mkdir(parents=True, exist_ok=True)
    namespace = f'/soak_{os.getpid()}'
    pfile = params_file(log_dir)
    info = dict(machine(), cmd_vel_convention=convention, params_file=str(pfile),
                namespace=namespace, log_dir=str(log_dir))
    targets = [float(t) for t in opts.targets.split(',')]
    rng = random.Random(opts.seed)
    n_windows = int(opts.duration // opts.period)
    mon = SoakMonitor(namespace, opts.duration)
    group = ProcessGroup(root=ROOT)
    procs = {name: group.start(name, None, namespace, params_file=pfile, log_dir=log_dir)
             for name in NODES}
    rows, exits, order, cpu0 = [], {}, [], {}
    result = {}
    stop_reason = None
    try:
        while len(order) < n_windows:
            cycle = targets[:]
            rng.shuffle(cycle)
            order += cycle
        order = order[:n_windows]
        deadline = time.monotonic() + 120.0
        while mon.commands.count == 0:
            if time.monotonic() > deadline:
                stop_reason = 'no joint_commands within 120 s of the start'
                break
            time.sleep(0.1)
        mon.commands.take_window()
        mon.odom_gaps.take_window()
        for k, target in enumerate(order):
            if stop_reason:
                break
            start = mon.wall()
            stamp0 = None
            window_end = start + opts.period
            while mon.wall() < window_end:
                mon.publish_cmd_vel(cmd_vel_linear_x(target, convention))
                dead = [n for n, p in procs.items() if not p.alive]
                if dead:
                    stop_reason = f'{dead} exited during window {k}'
                    break
                if stamp0 is None and mon.wall() >= window_end - opts.measure:
                    stamp0 = mon.node.get_clock().now().nanoseconds * 1e-9
                time.sleep(0.5)
            row = _window_row(mon, procs, k, target, start,
                              stamp0 if stamp0 is not None else math.inf, cpu0)
            rows.append(row)
            planned = row['planned_speed_target']
            if k == 0 and planned is not None and abs(planned + target) < 1e-9 \
                    and abs(target) > 0:
                stop_reason = (f'cmd_vel convention {convention!r} is wrong: linear.x for '
                               f'speed {target} planned {planned}')
            if (k + 1) % opts.summary_every == 0 or stop_reason:
                print(f'[{mon.wall():7.1f} s] window {k}: target {target:+.3f} planned '
                      f'{planned} f={row["planned_frequency"]} odom {row["speed_odom_abs"]} '
                      f'gaps cmd {row["commands_max_gap_s"]} odom {row["odom_max_gap_s"]} '
                      f'divergences {row["plant_divergences"]} load {row["load_1min"]} '
                      f'rss plant {row["rss_mb_plant_sim"]:.1f}', flush=True)
            result = summarize(rows, mon, procs, opts, exits, info)
            Path(opts.out).write_text(json.dumps(result, indent=1))
    finally:
        for name, proc in procs.items():
            t = time.monotonic()
            rc = proc.stop(signal.SIGINT)
            exits[name] = {'returncode': rc, 'timed_out': proc.timed_out,
                           'seconds': round(time.monotonic() - t, 2),
                           'traceback': 'Traceback' in proc.text(),
                           'peak_rss_mb': proc.peak_rss}
        group.kill_all()
        result = summarize(rows, mon, procs, opts, exits, info)
        result['stop_reason'] = stop_reason
        if stop_reason:
            result['output_tail'] = {n: p.text(3000) for n, p in procs.items()}
        Path(opts.out).write_text(json.dumps(result, indent=1))
        mon.close()
    return result


def headline(result):
    """Return a few lines of summary (for bench/RESULTS.md)."""
    c, o = result['commands'], result['odom']
    lines = [
        f"windows {result['windows_done']} in {result['elapsed_s']} s; load 1-min "
        f"{result['load_1min']}; stop reason: {result.get('stop_reason')}",
        f"non-finite messages {result['nonfinite_messages']}; plant divergences "
        f"{result['plant_divergences']}, recoveries {result['plant_recoveries']}, "
        f"fault windows {result['plant_fault_windows']}",
        f"plans served {result['planner_plans_served']}, plan failures "
        f"{result['planner_plan_failures']}, windows not planned "
        f"{result['windows_not_planned']}; plant refusals {result['windows_refused_by_plant']}"
        f" (unexpected {result['refusals_unexpected']})",
        f"joint_commands: {c['messages']} msgs, max stamp gap {c['max_gap_s']} s, gaps over "
        f"{c['gaps_over_s']}",
        f"odom: {o['messages']} msgs, max stamp gap {o['max_gap_s']} s, gaps over "
        f"{o['gaps_over_s']}",
        'RSS after warm-up: ' + '; '.join(
            f'{n} {g}' for n, g in result['rss_after_warmup'].items()),
        'exits: ' + '; '.join(f'{n} {e}' for n, e in result['exits'].items()),
    ]
    return '\n'.join(lines)


def main(argv=None):
    """Run the soak from the command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='seconds')
    parser.add_argument('--period', type=float, default=10.0, help='seconds per target')
    parser.add_argument('--measure', type=float, default=4.0,
                        help='odom speed over the last this many seconds of a window')
    parser.add_argument('--warmup', type=float, default=300.0,
                        help='RSS growth counted after this many seconds')
    parser.add_argument('--targets', default=','.join(str(t) for t in DEFAULT_TARGETS),
                        help='comma separated model speeds (m/s)')
    parser.add_argument('--seed', type=int, default=12)
    parser.add_argument('--cmd-vel-convention', default='auto',
                        choices=('auto', 'model', 'rep103'))
    parser.add_argument('--out', default='bench/results/soak.json')
    parser.add_argument('--log-dir', default=None, help='node logs (default: a temp dir)')
    parser.add_argument('--summary-every', type=int, default=6, help='windows per line')
    opts = parser.parse_args(argv)
    check_local_dds()
    result = run(opts)
    print(headline(result))
    bad = (sum(result['nonfinite_messages'].values()) or result.get('stop_reason')
           or any(e['returncode'] != 0 or e['traceback'] for e in result['exits'].values()))
    return 1 if bad else 0


if __name__ == '__main__':
    raise SystemExit(main())
