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
``rectifier_demo``: planner, oscillator and plant in a closed loop.

The three nodes run on the scenario's parameter file (default: the 18-link
leech): ``gait_planner`` plans the optimal gait and latches it on ``gait``;
``cpg_oscillator`` fades it in and streams ``joint_commands``; ``plant_sim``
integrates the (nonlinear by default) dynamics behind its joint servo and
publishes ``odom`` and ``/clock`` as fast as it can in lockstep with the
commands (core/lockstep.py), every node running on that simulated time.  A
monitor records the centre of mass; the average speed over whole periods
after the fade-in is compared with the target and with the bilinear
prediction.  Figures go to ``--out``.

By default the nodes share one process and one executor; ``--processes``
starts them as separate processes (as ``ros2 run`` would) talking over DDS,
on the same simulated time.  ``--wall-clock`` runs every node on the wall
clock and the plant in real time instead, as on a robot.
"""

import argparse
import json
import math
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from .demo_steps import (diagnostic_number, in_model_axes, initial_target, max_joint_step,
                         parse_speed_steps, parse_twist_steps, path_figure, regulator_values,
                         run_steps,
                         settle_periods, SPEED_RTOL, step_driver, step_report, steps_out,
                         to_model_speed)
from .demo_streams import average_speed, stalled_time, stream_gaps, undisturbed_speed
from .ros_util import LATCHED_QOS, STREAM_SUB_QOS
from ..core.errors import RectifierValueError
from ..core.threads import limit_blas_threads
from ..scenarios import find_scenario, load_scenario
from ..testing import dds
from ..testing.processes import ProcessGroup

#: The monitor's stream subscriptions: reliable with a deep history, so that a monitor
#: descheduled for a while (its Python executor behind the DDS threads that fill the
#: history) loses nothing, and a gap in what it records is a gap of the stream.
MONITOR_QOS = QoSProfile(depth=10000, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


class Monitor(Node):
    """Records odometry (simulated time) and the latched gait."""

    def __init__(self, **kwargs):
        super().__init__('rectifier_demo_monitor', **kwargs)
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        self.samples = []
        #: (stamp, first joint's commanded velocity), (stamp, positions, velocities) of each
        #: command.
        self.rhythm = []
        self.positions = []
        #: The oscillator's last /diagnostics values (strings, as sent).
        self.oscillator_status = {}
        #: (stamp, arrival) of every command and odometry message, node-clock seconds.
        self.command_times = []
        self.odom_times = []
        self.gait_msgs = 0
        #: Simulated time (latest odom stamp) at which each gait message arrived.
        self.gait_times = []
        self.first_command = None
        #: The plant's last /diagnostics values (strings, as sent) and how many came in.
        self.plant_status = {}
        self.plant_statuses = 0
        self.create_subscription(Odometry, 'odom', self._on_odom, MONITOR_QOS)
        self.create_subscription(JointState, 'joint_commands', self._on_command, MONITOR_QOS)
        self.create_subscription(JointTrajectory, 'gait', self._on_gait, LATCHED_QOS)
        from diagnostic_msgs.msg import DiagnosticArray
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 STREAM_SUB_QOS)
        self.plan_client = self.create_client(Trigger, 'gait_planner/plan_gait')

    def _arrival(self):
        return 1e-9 * self.get_clock().now().nanoseconds

    def _on_odom(self, msg):
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        p, v, q = msg.pose.pose.position, msg.twist.twist.linear, msg.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        self.samples.append((t, p.x, p.y, v.x, v.y, yaw))
        self.odom_times.append((t, self._arrival()))

    def _on_command(self, msg):
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if self.first_command is None:
            self.first_command = t
        self.command_times.append((t, self._arrival()))
        if len(msg.velocity):
            self.rhythm.append((t, msg.velocity[0]))
        self.positions.append((t, np.array(msg.position), np.array(msg.velocity)))

    def _on_gait(self, msg):
        self.gait_msgs += 1
        self.gait_times.append(self.sim_time)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.endswith('plant_sim'):
                self.plant_status = {kv.key: kv.value for kv in status.values}
                self.plant_statuses += 1
            elif status.name.endswith('cpg_oscillator'):
                self.oscillator_status = {kv.key: kv.value for kv in status.values}

    @property
    def sim_time(self):
        """Latest simulated time seen on odom."""
        return self.samples[-1][0] if self.samples else 0.0


def node_parameters(args, scenario_path):
    """Per-node overrides on top of the scenario file."""
    # The plant owns the clock and runs as fast as it integrates in lockstep with the
    # commands (it never steps past the newest command by more than one command interval),
    # in one executor or across processes alike; --wall-clock: every node on the wall
    # clock and the plant in real time, as on a robot.
    sim_time = not args.wall_clock
    planner = {'use_sim_time': sim_time}
    oscillator = {'use_sim_time': sim_time, 'rate_hz': float(args.rate),
                  'transition_time': float(args.transition_time),
                  'regulator.enabled': not args.no_regulate}
    if sim_time:
        # A process that pauses stops the lockstep clock; the oscillator's watchdog on a
        # stalled clock (wall time) waits as long as the plant waits for a command, longer
        # than the pauses of a loaded machine (up to ~1 s, docs/reliability.md).
        oscillator['clock_timeout'] = 5.0
    plant = {'scenario': str(scenario_path), 'dynamics': args.dynamics,
             'input_mode': 'shape', 'publish_clock': sim_time,
             'real_time_factor': 0.0 if sim_time else 1.0, 'lockstep': True,
             'publish_rate': float(args.rate)}
    if args.objective:
        planner['objective'] = args.objective
    if args.refine != 'none':
        planner['refine'] = args.refine
    return {'gait_planner': planner, 'cpg_oscillator': oscillator, 'plant_sim': plant}


def _to_parameters(values):
    return [Parameter(k, value=v) for k, v in values.items()]


def _plan_summary(monitor, executor, timeout=20.0):
    if not monitor.plan_client.wait_for_service(timeout_sec=timeout):
        raise RuntimeError('the gait planner did not come up')
    future = monitor.plan_client.call_async(Trigger.Request())
    executor.spin_until_future_complete(future, timeout_sec=timeout)
    if not future.done():
        raise RuntimeError('~/plan_gait did not answer')
    response = future.result()
    summary = json.loads(response.message)
    if not response.success:
        raise RuntimeError(f'planning failed: {summary.get("message", response.message)}')
    return summary


def _in_process(args, scenario_path, params, context):
    from .cpg_oscillator import CpgOscillator
    from .gait_planner import GaitPlanner
    from .plant_sim import PlantSim
    cli = ['--ros-args', '--params-file', str(scenario_path)]
    nodes = [GaitPlanner(context=context, cli_args=cli,
                         parameter_overrides=_to_parameters(params['gait_planner'])),
             CpgOscillator(context=context, cli_args=cli,
                           parameter_overrides=_to_parameters(params['cpg_oscillator'])),
             PlantSim(context=context, cli_args=cli,
                      parameter_overrides=_to_parameters(params['plant_sim']))]
    return nodes, []


def _processes(scenario_path, params):
    """Start the three nodes as processes; their output goes to files in a fresh directory."""
    group = ProcessGroup(log_dir=Path(tempfile.mkdtemp(prefix='rectifier_demo_')))
    for name in ('plant_sim', 'cpg_oscillator', 'gait_planner'):
        group.start(name, params[name], params_file=scenario_path)
    return group


def run(args):
    """Run the closed loop; return the JSON-able result."""
    t_wall = time.perf_counter()
    scenario = load_scenario(args.scenario, {'objective': args.objective}
                             if args.objective else None)
    scenario_path = find_scenario(args.scenario)
    params = node_parameters(args, scenario_path)
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes, group = [], None
    executor = SingleThreadedExecutor(context=context)
    try:
        if args.processes:
            group = _processes(scenario_path, params)
        else:
            nodes, _ = _in_process(args, scenario_path, params, context)
        monitor = Monitor(context=context, parameter_overrides=[
            Parameter('use_sim_time', value=False)])
        for node in nodes + [monitor]:
            executor.add_node(node)
        summary = _plan_summary(monitor, executor)
        period = summary['period']
        deadline = time.monotonic() + args.timeout
        while monitor.first_command is None:
            if time.monotonic() > deadline:
                raise RuntimeError('no joint_commands from the oscillator')
            executor.spin_once(timeout_sec=0.05)
        # Measure after the fade-in (transition_time), the plant's engage blend and
        # a few periods of transient.
        settle = (monitor.first_command + args.transition_time + 0.5
                  + args.transient_periods * period)
        t_end = settle + args.periods * period
        at_start = None
        while monitor.sim_time < t_end + 0.05:
            if at_start is None and monitor.sim_time >= settle:
                at_start = dict(monitor.plant_status)
            if time.monotonic() > deadline:
                raise RuntimeError(f'the closed loop reached only t = {monitor.sim_time:.2f} s '
                                   f'of {t_end:.2f} s simulated in {args.timeout:g} s')
            if group is not None and any(not p.alive for p in group.procs):
                errs = [p.stderr()[-2000:] for p in group.procs if not p.alive]
                raise RuntimeError('a node process exited early:\n' + '\n'.join(errs))
            executor.spin_once(timeout_sec=0.05)
        # The plant's counters as of after the window: its next /diagnostics (1 Hz).
        seen, wait_until = monitor.plant_statuses, time.monotonic() + 3.0
        while monitor.plant_statuses == seen and time.monotonic() < wait_until:
            executor.spin_once(timeout_sec=0.05)
        # odom is base_link's start pose (REP 103/105); the report is in the model's axes
        # and sign (those of the speed parameter), through models/base_link.py.
        model_samples = in_model_axes(monitor.samples, scenario.bundle)
        vx, vy = average_speed(model_samples, settle, t_end)
        duration = t_end - monitor.samples[0][0]
        interval = 1.0 / args.rate
        streams = (('commands', monitor.command_times), ('odom', monitor.odom_times))
        if not args.wall_clock:
            # Simulated time: a gap is a pause of the stamps (the plant stepped on without
            # commands); a descheduled process stops the clock instead of costing motion.
            streams = tuple((name, [(s, s) for s, _ in times]) for name, times in streams)
        stalls = {name: stalled_time(times, settle, t_end, interval) for name, times in streams}
        gaps = np.concatenate([stream_gaps(times, settle, t_end, interval)
                               for _, times in streams])
        clean = undisturbed_speed(model_samples, settle, period, args.periods, gaps)
        plant_status = dict(monitor.plant_status)
        before = diagnostic_number((at_start or {}).get('lockstep_timeouts'))
        regulator = regulator_values(nodes, monitor, executor)
        to_model = to_model_speed(scenario)
        start = step_report(monitor.samples, monitor.rhythm, monitor.positions,
                            monitor.first_command + args.transition_time, t_end, to_model)
        steady_step = max_joint_step(monitor.positions, settle, t_end, jump=True)

        def check():
            if time.monotonic() > deadline:
                raise RuntimeError(f'the steps reached only t = {monitor.sim_time:.2f} s '
                                   f'simulated in {args.timeout:g} s')
            if group is not None and any(not p.alive for p in group.procs):
                raise RuntimeError('a node process exited during the steps')

        steps = []
        if args.speed_steps or args.twist_steps:
            steps = run_steps(monitor, lambda: executor.spin_once(timeout_sec=0.05),
                              step_driver(args, monitor, executor),
                              args.speed_steps or args.twist_steps, args.step_periods,
                              to_model if args.speed_steps else None, check,
                              initial=initial_target(args, scenario, summary))
    except BaseException:
        if group is not None:
            print(f'rectifier_demo: node logs kept in {group.defaults["log_dir"]}',
                  file=sys.stderr)
        raise
    else:
        if group is not None:
            shutil.rmtree(group.defaults['log_dir'], ignore_errors=True)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        if group is not None:
            group.stop_all(timeout=10.0)
        rclpy.try_shutdown(context=context)
    wall = time.perf_counter() - t_wall

    gait = scenario.plan().gait
    from ..core import simulate
    from ..core.plant import BilinearPlant
    bilinear = simulate.simulate(BilinearPlant(scenario.model), gait, periods=2 * args.periods,
                                 mode='shape')
    out = {
        'scenario': scenario.name, 'objective': summary['objective'],
        'frequency': summary['frequency'], 'period': period,
        'speed_target': summary['speed_target'], 'speed_predicted': summary['speed_predicted'],
        'speed_achieved': vx, 'lateral_speed_achieved': vy,
        'speed_bilinear_simulation': float(bilinear.average_velocity()[0]),
        'dynamics': args.dynamics, 'periods_measured': args.periods,
        'simulated_time': duration, 'wall_time': wall, 'processes': bool(args.processes),
        # Time the command / odometry streams stood still in the measured window (gaps
        # over three intervals: arrivals at the monitor on the wall clock, stamps on
        # simulated time), and the longest gap: on the wall clock a stalled process costs
        # motion (the plant holds its shape until commands resume).  The speed over the
        # periods no stall disturbed is the loop's own.
        'stalled_time': max(v[0] for v in stalls.values()),
        'stream_gap_max': {k: v[1] for k, v in stalls.items()},
        'speed_undisturbed': clean[0], 'periods_undisturbed': clean[1],
        'periods_disturbed': clean[2],
        'window': [settle, t_end],
        'clock': 'wall' if args.wall_clock else 'simulated (plant /clock)',
        # The plant's lockstep counters (its last /diagnostics): waits for a command, and
        # waits that ran out (then the plant stepped on without commands).
        'lockstep': {k: diagnostic_number(plant_status.get(k)) for k in (
            'lockstep_state', 'lockstep_waits', 'lockstep_timeouts', 'lockstep_wall_waited',
            'lockstep_longest_wait', 'lockstep_interval')},
        # Waits that ran out from the window's start (its first /diagnostics after it) on.
        'lockstep_timeouts_in_window': (
            None if before is None or not plant_status
            else diagnostic_number(plant_status['lockstep_timeouts']) - before),
        'plan': summary, 'figures': [],
        'regulated': not args.no_regulate, 'refine': summary.get('refine', 'none'),
        'frequency_scale': regulator.get('frequency_scale'),
        'curvature_bias': regulator.get('curvature_bias'),
        'regulator_state': regulator.get('regulator_state'),
        'regulator_saturated': regulator.get('regulator_saturated'),
        # Whole played periods from the end of the fade-in: speed (the speed parameter's
        # sign) per period and the periods until within 2 % of the target for good.
        'speed_per_period': [float(v) for v in start['speeds']],
        'settle_periods': settle_periods((start['speeds'], summary['speed_target'],
                                          SPEED_RTOL, 0.0)),
        'max_joint_step_steady': steady_step[0], 'max_joint_jump_steady': steady_step[1],
        'steps': steps_out(args, args.speed_steps or args.twist_steps or [], steps),
    }
    if args.plot and steps:
        Path(args.plot).mkdir(parents=True, exist_ok=True)
        out['figures'].append(path_figure(
            monitor.samples, out['steps'], Path(args.plot) / f'{scenario.name}_path_odom.png',
            f'{scenario.name}: base_link path in odom'))
    if args.out:
        out['figures'] += figures(scenario, gait, model_samples, settle, t_end, bilinear,
                                  args.out, summary)
    return out


def figures(scenario, gait, samples, settle, t_end, bilinear, outdir, summary):
    """Plan figures plus the closed-loop speed over time."""
    from ..plots import gait as plots
    from ..core.solver import GaitResult
    Path(outdir).mkdir(parents=True, exist_ok=True)
    result = GaitResult('ok', '', gait)
    paths = plots.plan_figures(scenario, result, outdir)
    arr = np.asarray(samples)
    runs = [(f'closed loop ({summary.get("objective")}, ROS nodes)', arr[:, 0], arr[:, 3:5]),
            ('bilinear (2.6), prescribed shape', bilinear.t, bilinear.v)]
    paths.append(plots.speed_over_time(runs, Path(outdir) / f'{scenario.name}_closed_loop.png',
                                       target=gait.speed_target, window=(settle, t_end),
                                       title=f'{scenario.name}: closed loop vs bilinear'))
    return paths


def build_parser():
    """Arguments of ``rectifier_demo``."""
    p = argparse.ArgumentParser(prog='rectifier_demo', description=__doc__.split('\n\n')[1])
    p.add_argument('--scenario', default='leech', help='shipped scenario or parameter file')
    p.add_argument('--objective', help="objective (default: the scenario's)")
    p.add_argument('--dynamics', choices=('nonlinear', 'bilinear'), default='nonlinear')
    p.add_argument('--periods', type=int, default=10, help='periods averaged')
    p.add_argument('--transient-periods', type=int, default=None,
                   help='periods skipped after the fade-in (default 10 regulated, else 4)')
    p.add_argument('--no-regulate', action='store_true',
                   help='open loop: the oscillator does not regulate the twist from odom')
    p.add_argument('--refine', choices=('none', 'nonlinear'), default='none',
                   help="the planner's refine parameter")
    p.add_argument('--speed-steps', type=parse_speed_steps, default=None,
                   help="V1,V2,...: targets in the speed parameter's sign, one per step")
    p.add_argument('--twist-steps', type=parse_twist_steps, default=None,
                   help='"VX:WZ,...": cmd_vel twists (REP 103), one per step')
    p.add_argument('--step-periods', type=int, default=12, help='played periods per step')
    p.add_argument('--plot', default='', help='directory of the path figure of the steps')
    p.add_argument('--transition-time', type=float, default=1.0,
                   help='oscillator fade-in time (s)')
    p.add_argument('--rate', type=float, default=200.0, help='command rate (Hz)')
    p.add_argument('--processes', action='store_true', help='one process per node')
    p.add_argument('--wall-clock', action='store_true',
                   help='every node on the wall clock, the plant in real time')
    p.add_argument('--timeout', type=float, default=120.0, help='wall-time limit (s)')
    p.add_argument('--out', default='out', help='figure directory ("" = none)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    return p


def main(argv=None):
    """Entry point of ``rectifier_demo``."""
    limit_blas_threads(1)
    dds.keep_local(os.environ)
    args = build_parser().parse_args(argv)
    if args.transient_periods is None:
        args.transient_periods = 4 if args.no_regulate else 10
    if args.speed_steps and args.twist_steps:
        print('rectifier_demo: error: --speed-steps and --twist-steps exclude each other',
              file=sys.stderr)
        return 2
    if args.periods < 1 or args.rate <= 0 or args.transition_time <= 0 or \
            args.step_periods < 2:
        print('rectifier_demo: error: --periods, --rate and --transition-time must be positive'
              ' and --step-periods at least 2',
              file=sys.stderr)
        return 2
    try:
        out = run(args)
    except (RectifierValueError, RuntimeError) as exc:
        print(f'rectifier_demo: error: {exc}', file=sys.stderr)
        if args.json:
            print(json.dumps({'status': 'error', 'message': str(exc)}))
        return 1
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        err = out['speed_achieved'] / out['speed_target'] - 1
        print(f"{out['scenario']}: {out['objective']} gait at {out['frequency']:.2f} rad/s "
              f"(period {out['period']:.3f} s), phase lag "
              f"{math.degrees(out['plan']['phase_lag']):.0f} deg head to tail")
        print(f"  target speed          {out['speed_target']:+.4f} m/s")
        print(f"  bilinear prediction   {out['speed_predicted']:+.4f} m/s (4.10); "
              f"simulated {out['speed_bilinear_simulation']:+.4f} m/s")
        print(f"  achieved ({out['dynamics']}, ROS closed loop, {out['periods_measured']} periods)"
              f"  {out['speed_achieved']:+.4f} m/s ({100 * err:+.1f} % vs target)")
        print(f"  {out['simulated_time']:.2f} s of motion ({out['clock']} clock) in "
              f"{out['wall_time']:.1f} s wall")
        if out['periods_disturbed']:
            print(f"  streams stood still for {out['stalled_time']:.3f} s of the window "
                  '(a stalled process; the plant holds its shape meanwhile); over the '
                  f"{out['periods_undisturbed']} undisturbed periods "
                  f"{out['speed_undisturbed']:+.4f} m/s")
        if out['regulated']:
            scale, settle = out['frequency_scale'], out['settle_periods']
            scale = f'{scale:.4f}' if isinstance(scale, float) else scale
            settle = (f"within 2 % after {settle} period{'s' if settle != 1 else ''}"
                      if settle is not None else 'not within 2 % by the end')
            print(f"  regulator: {out['regulator_state']}, frequency_scale {scale}, {settle}")
        for step in out['steps']:
            yaw = (f", yaw rate {step['yaw_rate_achieved']:+.4f} of "
                   f"{step['yaw_rate_target']:+.4f} rad/s" if 'yaw_rate_target' in step else '')
            print(f"  step: {step['speed_achieved']:+.4f} of {step['speed_target']:+.4f} m/s"
                  f"{yaw}, settled after {step['settle_periods']} periods")
        for path in out['figures']:
            print(f'  figure: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
