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

"""Progress bars on a terminal (tqdm when installed), silent otherwise."""

import contextlib
import sys
import threading
import time

#: Runs shorter than this (s) show no bar.
DELAY = 0.5


def wanted(json_mode=False, stream=None):
    """Tell whether to draw a bar: only on a terminal and never in --json mode."""
    stream = sys.stderr if stream is None else stream
    return not json_mode and hasattr(stream, 'isatty') and stream.isatty()


class _Null:
    def update(self, n=1):
        pass

    def close(self):
        pass


def bar(total, desc, enabled, **options):
    """Return a bar over ``total`` steps on stderr (a no-op when disabled or without tqdm)."""
    if not enabled:
        return _Null()
    try:
        from tqdm import tqdm
    except ImportError:
        return _Null()
    kwargs = {'unit': 'case', 'delay': DELAY, 'file': sys.stderr, 'dynamic_ncols': True}
    kwargs.update(options)
    return tqdm(total=total, desc=desc, **kwargs)


@contextlib.contextmanager
def busy(desc, enabled, interval=0.2):
    """Show the elapsed time while a step of unknown length runs (a global search)."""
    progress = bar(None, desc, enabled, bar_format='{desc}: {elapsed}', leave=False)
    if isinstance(progress, _Null):
        yield
        return
    stop = threading.Event()
    t0 = time.monotonic()

    def tick():
        while not stop.wait(interval):
            if time.monotonic() - t0 >= DELAY:
                progress.refresh()

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        progress.close()
