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
Sweep results on disk: rows appended to a journal as they finish, then one table.

The journal ``FILE.rows.jsonl`` gets one JSON line per finished case, flushed at once, so
an interrupted sweep keeps every row it finished; ``--resume`` reads it (or the finished
table) and skips those cases.  The table ``FILE`` is Parquet for ``.parquet`` (needs
pyarrow; without it the table is written as CSV next to it) and CSV otherwise, rows in case
order.
"""

import csv
import json
import os

from .run import OUTPUT_COLUMNS


def journal_path(out):
    return f'{out}.rows.jsonl'


def remove_journal(out):
    """Drop the journal once the table holds every row."""
    try:
        os.remove(journal_path(out))
    except FileNotFoundError:
        pass


def parquet_available():
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def table_path(out):
    """Where the table goes: ``out``, or ``out`` with ``.csv`` when Parquet is unavailable."""
    if out.endswith('.parquet') and not parquet_available():
        return out[:-len('.parquet')] + '.csv'
    return out


class Journal:
    """Append-only JSON-lines file of finished rows."""

    def __init__(self, out, resume=False):
        self.path = journal_path(out)
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        self.rows = read_rows(out) if resume else []
        self._file = open(self.path, 'w')
        for row in self.rows:
            self._write(row)

    def _write(self, row):
        self._file.write(json.dumps(row, allow_nan=True) + '\n')
        self._file.flush()

    def append(self, row):
        self.rows.append(row)
        self._write(row)

    def close(self):
        self._file.close()


def read_rows(out):
    """Rows already finished for ``out``: the journal, else the table, else none."""
    path = journal_path(out)
    if os.path.exists(path):
        rows = []
        with open(path) as f:
            for line in f:
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:
                    break  # a line cut by the interruption
        return rows
    table = table_path(out)
    if not os.path.exists(table):
        return []
    if table.endswith('.parquet'):
        import pyarrow.parquet as pq
        return pq.read_table(table).to_pylist()
    with open(table, newline='') as f:
        return [{k: _from_csv(v) for k, v in row.items()} for row in csv.DictReader(f)]


def _from_csv(text):
    if text == '':
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def columns(rows):
    """Return the names of the input columns in first-seen order, then the output ones."""
    inputs = []
    for row in rows:
        for key in row:
            if key not in OUTPUT_COLUMNS and key not in inputs:
                inputs.append(key)
    return inputs + list(OUTPUT_COLUMNS)


def write_table(out, rows):
    """Write the rows (sorted by case) to the table; return its path."""
    path = table_path(out)
    rows = sorted(rows, key=lambda r: r['case'])
    cols = columns(rows)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + '.tmp'
    if path.endswith('.parquet'):
        import pyarrow as pa
        import pyarrow.parquet as pq
        pq.write_table(pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows]), tmp)
    else:
        with open(tmp, 'w', newline='') as f:
            writer = csv.DictWriter(f, fieldnames=cols)
            writer.writeheader()
            for row in rows:
                writer.writerow({c: ('' if row.get(c) is None else row.get(c)) for c in cols})
    os.replace(tmp, path)
    return path
