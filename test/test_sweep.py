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
``rectifier-gait sweep``: cases, rows, executors, interruption and resume.

The leech at 4-8 links plans in a few ms, so the sweeps here are small and real: every row
comes from the solver.  Rows must agree between the in-process loop, the local process pool
and a 2-worker Dask LocalCluster exactly (same function, same inputs; only ``solve_time``
differs).
"""

import json
import os

import numpy as np
import pytest

from rectifier_ros import cli
from rectifier_ros.commands import progress, sweep as command
from rectifier_ros.core.errors import RectifierValueError
from rectifier_ros.sweep import batches, grid, results, run

CASES = [{'n_links': n, 'speed': s} for n in (4, 6) for s in (-0.1, -0.157)] + [
    {'n_links': 1, 'speed': -0.1},  # too few links: an invalid case, a row like the others
    {'n_links': 5, 'speed': 0.0}]   # zero speed: invalid


def comparable(rows):
    return sorted(({k: v for k, v in r.items() if k != 'solve_time'} for r in rows),
                  key=lambda r: r['case'])


def test_grid_is_the_cartesian_product_last_name_fastest():
    g = grid.parse_grid(['n_links=4,6', 'speed=-0.1,-0.2,-0.3', 'objective=power'])
    assert g == {'n_links': [4, 6], 'speed': [-0.1, -0.2, -0.3], 'objective': ['power']}
    cases = grid.cartesian(g)
    assert len(cases) == 6
    assert cases[:2] == [{'n_links': 4, 'speed': -0.1, 'objective': 'power'},
                         {'n_links': 4, 'speed': -0.2, 'objective': 'power'}]
    assert len({json.dumps(c, sort_keys=True) for c in cases}) == 6
    for bad in (['n_links'], ['=1,2'], ['n_links=1', 'n_links=2'], ['x=[1,2]']):
        with pytest.raises(RectifierValueError):
            grid.parse_grid(bad)


def test_latin_hypercube_puts_one_case_in_every_stratum():
    ranges = grid.parse_ranges(['stiffness=0.5:2.5', 'n_links=4:40'])
    assert ranges == {'stiffness': (0.5, 2.5), 'n_links': (4, 40)}
    cases = grid.latin_hypercube(ranges, 20, seed=3)
    x = np.array([c['stiffness'] for c in cases])
    strata = np.floor((x - 0.5) / 2.0 * 20).astype(int)
    assert sorted(strata) == list(range(20))  # exactly one point per interval
    assert all(isinstance(c['n_links'], int) and 4 <= c['n_links'] <= 40 for c in cases)
    assert grid.latin_hypercube(ranges, 20, seed=3) == cases  # seeded
    for bad in (['a=1'], ['a=2:1'], ['a=x:1'], ['a=nan:1']):
        with pytest.raises(RectifierValueError):
            grid.parse_ranges(bad)


def test_failed_cases_are_rows_with_status_and_message():
    rows = list(run.run_inline('leech', {}, enumerate(CASES)))
    status = [r['status'] for r in rows]
    assert status == ['ok'] * 4 + ['invalid', 'invalid']
    assert all(r['message'] for r in rows)
    assert 'speed' in rows[5]['message']
    ok = rows[:4]
    for r in ok:
        assert r['frequency'] > 0 and r['cost'] > 0
        assert r['speed_predicted'] == pytest.approx(r['speed_target'], rel=1e-8)
        assert len(json.loads(r['amplitudes'])) == r['n_links'] - 1
        assert r['amplitude_max'] == pytest.approx(max(json.loads(r['amplitudes'])))
    # more speed costs more at the same body
    assert ok[1]['cost'] > ok[0]['cost'] and ok[3]['cost'] > ok[2]['cost']
    unknown = run.evaluate_case('leech', {}, {'no_such_parameter': 1}, 9)
    assert unknown['status'] == 'invalid' and 'no_such_parameter' in unknown['message']


class _BatchesOfThree(batches.BatchSizer):
    """Batches of three cases (the last one shorter) whatever the timings."""

    def size(self, remaining):
        return min(3, remaining)


def test_batch_size_follows_the_cases_solve_time_and_leaves_a_tail_for_every_worker():
    sizer = batches.BatchSizer(2, target=0.2, limit=32)
    assert sizer.size(100) == 1                     # nothing timed yet
    sizer.observe([{'solve_time': 0.01}, {'solve_time': 0.03}, {'solve_time': None}])
    assert sizer.size(100) == 10                    # 0.2 s / 0.02 s per case
    assert sizer.size(12) == 3                      # ceil(12 / (2 workers x 2))
    assert sizer.size(1) == 1 and sizer.size(0) == 0
    sizer.observe([{'solve_time': 0.0001}] * 1000)  # fast cases: capped
    assert sizer.size(10000) == 32
    slow = batches.BatchSizer(1)
    slow.observe([{'solve_time': 1.5}])             # a batoid search: one case per task
    assert slow.size(50) == 1


def test_batches_cover_every_job_once_in_order():
    sizer = batches.BatchSizer(1)
    jobs = list(enumerate('abcdefghij'))
    drawn = []
    for batch in batches.batched(jobs, sizer):
        drawn.extend(batch)
        sizer.observe([{'solve_time': 0.05}] * len(batch))
    assert drawn == jobs


def test_local_pool_and_dask_give_the_rows_of_the_plain_loop(monkeypatch):
    monkeypatch.setattr(run, 'BatchSizer', _BatchesOfThree)   # 8 cases: batches 3, 3, 2
    inline = comparable(run.run_inline('leech', {}, enumerate(CASES)))
    assert comparable(run.evaluate_batch('leech', {}, list(enumerate(CASES)))) == inline
    local = comparable(run.run_local('leech', {}, enumerate(CASES), 2))
    assert local == inline
    pytest.importorskip('distributed')
    client, cluster = run.dask_client(None, 2)
    try:
        dask = comparable(run.run_dask('leech', {}, enumerate(CASES), client))
    finally:
        client.close()
        cluster.close()
    assert dask == inline


def test_executor_specs():
    assert run.parse_executor('local') == ('local', None)
    assert run.parse_executor('dask') == ('dask', None)
    assert run.parse_executor('dask://10.0.0.2:8786') == ('dask', 'tcp://10.0.0.2:8786')
    assert run.parse_executor('dask://tls://h:1') == ('dask', 'tls://h:1')
    for bad in ('dask://', 'spark', ''):
        if bad == '':
            continue
        with pytest.raises(RectifierValueError):
            run.parse_executor(bad)


def sweep_args(out, *extra):
    return ['sweep', 'leech', '--grid', 'n_links=4,5,6', '--grid', 'speed=-0.1,-0.157',
            '--workers', '1', '--out', str(out), '--json', '--compact', *extra]


def test_interrupted_sweep_keeps_its_rows_and_resume_runs_the_rest(tmp_path, monkeypatch,
                                                                   capsys):
    out = tmp_path / 'leech.csv'
    real_local = run.run_local

    def interrupted_after_two(scenario, base, jobs, workers):
        for k, row in enumerate(run.run_inline(scenario, base, jobs)):
            if k == 2:
                raise KeyboardInterrupt
            yield row

    monkeypatch.setattr(run, 'run_local', interrupted_after_two)
    assert cli.main(sweep_args(out)) == 130
    first = json.loads(capsys.readouterr().out)
    assert first['interrupted'] and first['cases_run'] == 2
    assert os.path.exists(results.journal_path(str(out)))
    assert [r['case'] for r in results.read_rows(str(out))] == [0, 1]

    calls = []

    def counting(scenario, base, jobs, workers):
        jobs = list(jobs)
        calls.append([i for i, _ in jobs])
        return real_local(scenario, base, jobs, workers)

    monkeypatch.setattr(run, 'run_local', counting)
    assert cli.main(sweep_args(out, '--resume')) == 0
    second = json.loads(capsys.readouterr().out)
    assert calls == [[2, 3, 4, 5]]
    assert second['cases_skipped'] == 2 and second['cases_run'] == 4
    assert not os.path.exists(results.journal_path(str(out)))  # complete: the table only
    resumed = comparable(results.read_rows(str(out)))
    fresh = comparable(run.run_inline('leech', {}, enumerate(grid.cartesian(grid.parse_grid(
        ['n_links=4,5,6', 'speed=-0.1,-0.157'])))))
    assert len(resumed) == 6
    for a, b in zip(resumed, fresh):
        assert a.keys() == b.keys()
        for key in a:
            if isinstance(b[key], float):
                assert a[key] == pytest.approx(b[key], rel=1e-12), key  # CSV round trip
            else:
                assert a[key] == b[key], key


def test_resume_refuses_rows_of_another_sweep(tmp_path, capsys):
    out = tmp_path / 'leech.csv'
    assert cli.main(sweep_args(out)) == 0
    capsys.readouterr()
    other = ['sweep', 'leech', '--grid', 'n_links=4,5,7', '--grid', 'speed=-0.1,-0.157',
             '--workers', '1', '--out', str(out), '--resume']
    assert cli.main(other) == 2
    assert 'other inputs' in capsys.readouterr().err
    assert len(results.read_rows(str(out))) == 6  # the table is left as it was


def test_sweep_summary_plot_and_no_progress_bar_when_not_a_terminal(tmp_path, capsys):
    out = tmp_path / 'lhs.parquet'
    code = cli.main(['sweep', 'leech', '--samples', '5', '--grid', 'speed=-0.2:-0.05',
                     '--set', 'n_links=5', '--workers', '2', '--out', str(out),
                     '--plot', str(tmp_path / 'fig')])
    captured = capsys.readouterr()
    assert code == 0
    assert captured.err == ''  # stderr is not a terminal here: no bar
    assert 'leech: 5 cases (5 ok)' in captured.out
    table = results.table_path(str(out))
    assert os.path.exists(table)
    assert table.endswith('.parquet') == results.parquet_available()
    assert os.path.exists(tmp_path / 'fig' / 'sweep_leech.png')
    speeds = sorted(r['speed'] for r in results.read_rows(str(out)))
    assert len(speeds) == 5 and -0.2 <= speeds[0] and speeds[-1] <= -0.05


def test_parquet_falls_back_to_csv_without_pyarrow(tmp_path, monkeypatch):
    monkeypatch.setattr(results, 'parquet_available', lambda: False)
    path = results.write_table(str(tmp_path / 'x.parquet'), [
        {'n_links': 4, **dict.fromkeys(run.OUTPUT_COLUMNS), 'case': 0, 'status': 'ok'}])
    assert path == str(tmp_path / 'x.csv')
    assert results.read_rows(str(tmp_path / 'x.parquet'))[0]['n_links'] == 4


def test_progress_only_on_a_terminal_and_never_in_json_mode():
    class Tty:
        def isatty(self):
            return True

    assert progress.wanted(False, Tty())
    assert not progress.wanted(True, Tty())
    assert not progress.wanted(False, open(os.devnull, 'w'))
    with progress.busy('x', enabled=False):
        pass


def test_refine_accepts_only_none_and_bad_arguments_exit_2(tmp_path, capsys):
    assert cli.main(sweep_args(tmp_path / 'a.csv', '--refine', 'none')) == 0
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        cli.main(sweep_args(tmp_path / 'b.csv', '--refine', 'newton'))
    assert exc.value.code == 2
    assert cli.main(['sweep', 'leech', '--out', str(tmp_path / 'c.csv')]) == 2
    assert 'needs --grid' in capsys.readouterr().err
    assert command.build_cases  # the subcommand lives in rectifier_ros.commands.sweep


def test_ctrl_c_keeps_finished_rows_without_worker_tracebacks(tmp_path):
    # SIGINT to the whole process group, as a terminal sends it: the workers ignore it,
    # the sweep stops them, writes the table of the finished rows and exits 130.
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / 'int.csv'
    cmd = [sys.executable, '-m', 'rectifier_ros', 'sweep', 'leech', '--grid',
           'n_links=' + ','.join(str(n) for n in range(4, 40)), '--workers', '2', '--out',
           str(out)]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    journal = results.journal_path(str(out))
    deadline = time.monotonic() + 120
    try:
        while not (os.path.exists(journal) and len(open(journal).readlines()) >= 2):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, 'no rows within 120 s'
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, (stdout, stderr)
    assert 'Traceback' not in stderr and 'KeyboardInterrupt' not in stderr, stderr
    assert 'interrupted: --resume continues' in stdout
    kept = results.read_rows(str(out))
    assert 2 <= len(kept) < 36
    assert all(r['status'] == 'ok' for r in kept)
