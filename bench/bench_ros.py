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
ROS benchmarks (service, stream, memory and soak sections): nodes as processes.

* **service**: round-trip latency of ``~/plan_gait`` (std_srvs/Trigger) of a
  ``gait_planner`` on the leech, from a node that only calls it
  (:class:`rosprobe.Caller`, EventsExecutor; future + event, no polling):
  p50 / p99 over ``calls`` calls, the solver's own time from the reply's
  JSON and the per-call difference (ROS + node overhead), back-to-back
  throughput (sequential, and 8 calls in flight).  ``service_compare`` runs
  several planners (other source trees, other executors) with interleaved
  calls, and ``python bench/bench_ros.py`` does that from the command line.
* **stream**: ``gait_planner`` + ``cpg_oscillator`` + ``plant_sim`` (leech,
  :data:`LOOP_PLANT`: nonlinear, torque input, real time) in one namespace;
  for each executor of the oscillator (``--executor=events`` and ``single``)
  and each rate (``rate_hz`` set at run time through the parameter service):
  achieved rate, period (receive-time and stamp differences) and stamp-to-
  receive latency p50 / p99 / max, fraction of periods over 1.5x nominal, CPU
  share of the oscillator (psutil) and of the plant, the plant's real-time
  capacity.  Windows alternate between the executors (ABAB...) so that load
  drifts hit both; figures are medians over the windows.
* **memory**: peak RSS (VmHWM) of every node process, read just before SIGINT.
* **soak** (``--soak``): the closed loop for ``soak_seconds``; per 10 s
  window the command rate, the RSS of each node and the swimming speed from
  ``odom``.
"""

import json
import os
import statistics
import threading
import time

from common import distribution, median_dict
from nav_msgs.msg import Odometry
import numpy as np

NS = 1_000_000_000


def _float(values, key):
    try:
        return float(values[key])
    except (KeyError, TypeError, ValueError):
        return None


# -- service ---------------------------------------------------------------------------------
def _solve_time(resp):
    try:
        return float(json.loads(resp.message)['solve_time'])
    except (KeyError, TypeError, ValueError):
        return None


def _call_figures(latencies, solves):
    """Latency, node-internal solve time and their per-call difference (the ROS overhead)."""
    pairs = [(lat, sol) for lat, sol in zip(latencies, solves) if sol is not None]
    out = {'latency_ms': distribution(latencies, 1e3),
           'solve_time_ms': distribution([sol for _, sol in pairs], 1e3),
           'overhead_ms': distribution([lat - sol for lat, sol in pairs], 1e3)}
    if pairs:
        out['overhead_ms_p50'] = round(1e3 * (statistics.median(latencies)
                                              - statistics.median(sol for _, sol in pairs)), 4)
    return out


def _start_planner(group, ns, args=(), root=None):
    kw = {} if root is None else {'root': root}
    return group.start('gait_planner', {'scenario': 'leech', 'plan_on_start': False}, ns,
                       args=args, **kw)


def _planner_client(caller, planner, ns):
    """Return a warmed-up client of the planner in ``ns`` (and None), or (None, an error)."""
    client = caller.trigger_client(f'{ns}/gait_planner/plan_gait')
    if not caller.wait_for_service(client, 60.0):
        return None, {'error': f'{ns}: plan_gait not available within 60 s',
                      'output': planner.text(800)}
    for _ in range(3):                     # warm-up: imports, first solve
        caller.call(client, 60.0)
    return client, None


def _caller(probe, client):
    """Return the caller of the service and whether it is new (a :class:`rosprobe.Caller`)."""
    if client == 'probe':
        return probe, False
    from rosprobe import Caller
    return Caller(executor=client), True


def service(group, probe, calls, args=(), client='events'):
    """
    Round-trip latency and throughput of ``~/plan_gait``.

    ``client``: ``'events'`` or ``'single'`` for a :class:`rosprobe.Caller`
    under that executor (a process whose node only calls the service),
    ``'probe'`` for the shared probe (also subscribed to /diagnostics).
    """
    ns = '/bench_service'
    planner = _start_planner(group, ns, args)
    out = {'scenario': 'leech', 'calls': calls, 'planner_args': list(args), 'client': client}
    caller, own = _caller(probe, client)
    try:
        srv, error = _planner_client(caller, planner, ns)
        if error:
            return error
        latencies, solves, failures = [], [], 0
        cpu0, t0 = planner.cpu_seconds(), time.perf_counter()
        for _ in range(calls):
            seconds, resp = caller.call(srv, 60.0)
            if resp is None or not resp.success:
                failures += 1
                continue
            latencies.append(seconds)
            solves.append(_solve_time(resp))
        elapsed = time.perf_counter() - t0
        out['cpu_share_planner'] = (planner.cpu_seconds() - cpu0) / elapsed
        out['failures'] = failures
        out.update(_call_figures(latencies, solves))
        out['throughput_sequential_per_s'] = len(latencies) / elapsed
        out['throughput_pipelined_per_s'] = _pipelined(caller, srv, max(8, calls // 4))
    finally:
        planner.stop()
        if own:
            caller.close()
    out['peak_rss_mb'] = planner.peak_rss
    return out


def service_compare(group, probe, calls, variants, client='events'):
    """
    Measure the round trip of several planners, calls interleaved (ABAB...), in one run.

    ``variants`` maps a name to ``{'root': source tree, 'args': node arguments}``
    (both optional), e.g. the committed code checked out elsewhere against the
    working tree, or two executors.  Interleaving makes load drifts on a shared
    machine hit every variant alike; the figures per variant are those of
    :func:`service`'s latency part, plus the median ratio to the first variant.
    ``client`` as in :func:`service`.
    """
    started = {}
    out = {'scenario': 'leech', 'calls': calls, 'client': client,
           'load_1min_start': os.getloadavg()[0], 'variants': {}}
    caller, own = _caller(probe, client)
    try:
        for k, (name, spec) in enumerate(variants.items()):
            ns = f'/bench_service_{k}'
            planner = _start_planner(group, ns, spec.get('args', ()), spec.get('root'))
            srv, error = _planner_client(caller, planner, ns)
            if error:
                out['variants'][name] = error
                continue
            started[name] = (planner, srv, [], [])
        for _ in range(calls):
            for planner, srv, latencies, solves in started.values():
                seconds, resp = caller.call(srv, 60.0)
                if resp is not None and resp.success:
                    latencies.append(seconds)
                    solves.append(_solve_time(resp))
    finally:
        for planner, *_ in started.values():
            planner.stop()
        if own:
            caller.close()
    out['load_1min_end'] = os.getloadavg()[0]
    first = None
    for name, (planner, _, latencies, solves) in started.items():
        res = {**variants[name], 'answered': len(latencies), **_call_figures(latencies, solves),
               'peak_rss_mb': planner.peak_rss}
        if first is None:
            first = res
        elif res['latency_ms'] and first['latency_ms']:
            res['latency_p50_ratio_to_first'] = round(
                res['latency_ms']['p50'] / first['latency_ms']['p50'], 4)
        out['variants'][name] = res
    return out


def _pipelined(probe, client, calls, in_flight=8):
    """Plans per second with ``in_flight`` calls outstanding (the server serializes them)."""
    from std_srvs.srv import Trigger
    lock = threading.Lock()
    state = {'sent': 0, 'done': 0}
    finished = threading.Event()

    def send():
        state['sent'] += 1
        client.call_async(Trigger.Request()).add_done_callback(done)

    def done(_future):
        with lock:
            state['done'] += 1
            if state['done'] >= calls:
                finished.set()
            elif state['sent'] < calls:
                send()

    t0 = time.perf_counter()
    with lock:
        for _ in range(min(in_flight, calls)):
            send()
    if not finished.wait(120.0):
        return None
    return calls / (time.perf_counter() - t0)


# -- stream --------------------------------------------------------------------------------
def window_stats(recv, stamp, rate):
    """Figures of one recorded window of a stream at nominal ``rate`` (Hz)."""
    if recv.size < 3:
        return {'messages': int(recv.size)}
    nominal = 1.0 / rate
    p_recv = np.diff(recv) / NS
    p_stamp = np.diff(stamp) / NS
    lat = (recv - stamp) / NS
    span = (recv[-1] - recv[0]) / NS
    return {'messages': int(recv.size),
            'rate_hz': (recv.size - 1) / span,
            'rate_stamps_hz': (recv.size - 1) / ((stamp[-1] - stamp[0]) / NS),
            'period_p50_ms': 1e3 * float(np.percentile(p_recv, 50)),
            'period_p99_ms': 1e3 * float(np.percentile(p_recv, 99)),
            'period_max_ms': 1e3 * float(np.max(p_recv)),
            'stamp_period_p99_ms': 1e3 * float(np.percentile(p_stamp, 99)),
            'stamp_period_max_ms': 1e3 * float(np.max(p_stamp)),
            'over_1_5x_fraction': float(np.mean(p_recv > 1.5 * nominal)),
            'stamp_over_1_5x_fraction': float(np.mean(p_stamp > 1.5 * nominal)),
            'latency_p50_ms': 1e3 * float(np.percentile(lat, 50)),
            'latency_p99_ms': 1e3 * float(np.percentile(lat, 99)),
            'latency_max_ms': 1e3 * float(np.max(lat))}


#: The plant of the loop: nonlinear leech driven by the commanded efforts.  (Shape input
#: behind the joint servo diverges after 10-30 s of a real-time ROS loop -- both with the
#: numpy and the compiled steps, not offline: see bench/RESULTS.md.)
LOOP_PLANT = {'dynamics': 'nonlinear', 'input_mode': 'torque'}


def _loop_nodes(group, ns, plant=None):
    planner = group.start('gait_planner', {'scenario': 'leech'}, ns)
    params = {'scenario': 'leech', 'real_time_factor': 1.0, **LOOP_PLANT, **(plant or {})}
    return planner, group.start('plant_sim', params, ns)


def stream(group, probe, rates, window_s, rounds, executors=('events', 'single'),
           plant_params=None):
    """Measure the oscillator stream at each rate and executor, with the plant running."""
    ns = '/bench_stream'
    planner, plant = _loop_nodes(group, ns, plant_params)
    capacity = int(max(rates) * window_s * 1.5) + 1000
    rec = probe.record_joint_states(f'{ns}/joint_commands', capacity)
    windows = {ex: {r: [] for r in rates} for ex in executors}
    procs = {'gait_planner': planner, 'plant_sim': plant}
    peak = {}
    errors = []
    try:
        for round_ in range(rounds):
            for ex in executors:
                osc = group.start('cpg_oscillator', {'rate_hz': float(rates[0])}, ns,
                                  args=[f'--executor={ex}'])
                try:
                    rec.start()
                    if not probe.wait_for_messages(rec, 20, 90.0):
                        errors.append(f'{ex}: no joint_commands within 90 s: '
                                      + osc.text(600) + plant.text(300))
                        continue
                    for rate in rates:
                        if not probe.set_parameters(f'{ns}/cpg_oscillator',
                                                    {'rate_hz': float(rate)}):
                            errors.append(f'{ex}: rate_hz {rate} refused')
                            continue
                        time.sleep(0.5)                      # the new period settles
                        windows[ex][rate].append(_window(probe, rec, rate, window_s, osc,
                                                         plant, ns))
                finally:
                    osc.stop()
                    peak['cpg_oscillator_' + ex] = max(peak.get('cpg_oscillator_' + ex) or 0,
                                                       osc.peak_rss or 0)
    finally:
        for p in procs.values():
            p.stop()
    for name, p in procs.items():
        peak[name] = p.peak_rss
    out = {'window_s': window_s, 'rounds': rounds, 'rates_hz': list(rates), 'errors': errors,
           'plant': {**LOOP_PLANT, **(plant_params or {})}, 'results': []}
    for ex in executors:
        for rate in rates:
            runs = windows[ex][rate]
            if runs:
                out['results'].append({'executor': ex, 'rate_hz_nominal': rate,
                                       'windows': len(runs), **median_dict(runs)})
    out['best_executor'] = _best(out['results'], rates)
    out['peak_rss_mb'] = peak
    return out


def _window(probe, rec, rate, seconds, osc, plant, ns):
    """Record one window; return its figures with the CPU shares and the load average."""
    rec.start()
    c_osc, c_plant, t0 = osc.cpu_seconds(), plant.cpu_seconds(), time.monotonic()
    since = time.monotonic()
    threading.Event().wait(seconds)
    recv, stamp = rec.stop()
    wall = time.monotonic() - t0
    res = window_stats(recv, stamp, rate)
    res['cpu_share_oscillator'] = (osc.cpu_seconds() - c_osc) / wall
    res['cpu_share_plant'] = (plant.cpu_seconds() - c_plant) / wall
    res['load_1min'] = os.getloadavg()[0]
    diag = probe.diagnostic(f'{ns.strip("/")}/plant_sim', newer_than=since, timeout=2.0)
    if diag is not None:
        res['plant_rtf_achieved'] = _float(diag, 'real_time_factor_achieved')
        res['plant_rtf_capacity'] = _float(diag, 'real_time_factor_capacity')
    return res


def _best(results, rates):
    """Pick the executor that holds the top rate best: achieved rate, then p99, then CPU."""
    by = {}
    for r in results:
        by.setdefault(r['executor'], {})[r['rate_hz_nominal']] = r
    if len(by) < 2:
        return next(iter(by), None)
    top = max(rates)

    def key(ex):
        res = by[ex].get(top, {})
        return (-(res.get('rate_hz') or 0.0), res.get('period_p99_ms') or 1e9,
                res.get('cpu_share_oscillator') or 1e9)
    return min(by, key=key)


# -- soak ----------------------------------------------------------------------------------
class _OdomRecorder:
    def __init__(self):
        self.samples = []

    def __call__(self, msg):
        p = msg.pose.pose.position
        self.samples.append((time.monotonic(), p.x, p.y))


def soak(group, probe, seconds, rate, executor, window_s=10.0, plant_params=None):
    """Run the closed loop for ``seconds``: rate, RSS and speed per window."""
    ns = '/bench_soak'
    planner, plant = _loop_nodes(group, ns, plant_params)
    osc = group.start('cpg_oscillator', {'rate_hz': float(rate)}, ns,
                      args=[f'--executor={executor}'])
    procs = {'gait_planner': planner, 'plant_sim': plant, 'cpg_oscillator': osc}
    rec = probe.record_joint_states(f'{ns}/joint_commands', int(rate * window_s * 2) + 1000)
    odom = _OdomRecorder()
    probe.node.create_subscription(Odometry, f'{ns}/odom', odom, 50)
    rows = []
    try:
        rec.start()
        if not probe.wait_for_messages(rec, 20, 90.0):
            return {'error': 'no joint_commands within 90 s', 'output': osc.text(600)}
        threading.Event().wait(5.0)            # the CPG fades in (transition_time 2 s)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            k0 = len(odom.samples)
            res = _window(probe, rec, rate, window_s, osc, plant, ns)
            seg = np.array(odom.samples[k0:])
            if len(seg) > 2:
                # Path speed: the chain may turn (torque input), so length over time.
                path = np.sum(np.hypot(np.diff(seg[:, 1]), np.diff(seg[:, 2])))
                res['speed_m_s'] = float(path / (seg[-1, 0] - seg[0, 0]))
            diag = probe.diagnostic('bench_soak/plant_sim', timeout=1.0) or {}
            res['plant_fault'] = diag.get('fault') or None
            for name, p in procs.items():
                res[f'rss_mb_{name}'] = p.rss_mb()
            res['t_s'] = round(seconds - (end - time.monotonic()), 1)
            rows.append({k: res.get(k) for k in (
                't_s', 'rate_hz', 'period_p99_ms', 'over_1_5x_fraction', 'speed_m_s',
                'plant_fault', 'cpu_share_oscillator', 'cpu_share_plant', 'plant_rtf_achieved',
                'load_1min',
                'rss_mb_gait_planner', 'rss_mb_plant_sim', 'rss_mb_cpg_oscillator')})
    finally:
        for p in procs.values():
            p.stop()
    out = {'seconds': seconds, 'rate_hz_nominal': rate, 'executor': executor,
           'window_s': window_s, 'plant': {**LOOP_PLANT, **(plant_params or {})},
           'windows': rows}
    if rows:
        speeds = [r['speed_m_s'] for r in rows if r.get('speed_m_s') is not None]
        out['rate_hz_min'] = min(r['rate_hz'] or 0 for r in rows)
        out['rate_hz_median'] = statistics.median(r['rate_hz'] or 0 for r in rows)
        if speeds:
            out['speed_m_s_median'] = statistics.median(speeds)
            out['speed_rel_spread'] = (max(speeds) - min(speeds)) / max(
                abs(statistics.median(speeds)), 1e-12)
        for name in procs:
            series = [r[f'rss_mb_{name}'] for r in rows if r.get(f'rss_mb_{name}')]
            if len(series) >= 2:
                minutes = (rows[-1]['t_s'] - rows[0]['t_s']) / 60.0
                out[f'rss_mb_{name}'] = {'first': series[0], 'last': series[-1],
                                         'max': max(series),
                                         'growth_mb_per_min': (series[-1] - series[0])
                                         / max(minutes, 1e-9)}
    out['peak_rss_mb'] = {name: p.peak_rss for name, p in procs.items()}
    return out


def main(argv=None):
    """Compare planners' round trips: ``--variant NAME=ROOT[,NODE_ARG...]`` (repeatable)."""
    import argparse
    import sys
    from common import check_local_dds, ROOT
    from rectifier_ros.testing.processes import ProcessGroup
    from rosprobe import Probe
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--calls', type=int, default=100, help='calls per variant')
    parser.add_argument('--variant', action='append', default=[],
                        help='NAME=ROOT[,ARG...]: source tree (empty = this one), node args')
    parser.add_argument('--client', default='events', choices=('events', 'single', 'probe'),
                        help='executor of the calling node (probe: the shared probe)')
    opts = parser.parse_args(argv)
    variants = {}
    for text in opts.variant or ['current=']:
        name, _, rest = text.partition('=')
        root, *args = rest.split(',')
        variants[name] = {'root': os.path.abspath(root) if root else ROOT, 'args': args}
    check_local_dds()
    probe = Probe()
    try:
        with ProcessGroup(root=ROOT) as group:
            out = service_compare(group, probe, opts.calls, variants, opts.client)
    finally:
        probe.close()
    json.dump(out, sys.stdout, indent=1)
    print()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
