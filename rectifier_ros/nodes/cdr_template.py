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
The CDR bytes of a message with its numeric fields located (for a publisher's bytes).

``rclpy`` converts a message to its C form field by field on every publish; for a message
of fixed layout (same strings, same sequence lengths) only the numbers change, so the
bytes ``serialize_message`` produced once can be published with new numbers put in their
place (``Publisher.publish`` accepts ``bytes``; :mod:`.markers` builds its streams on
this).  The fields are found by value:
the template is built with distinct sentinel values (:func:`sentinels_f64`,
:func:`sentinel_seconds`) and :meth:`CdrTemplate.locate_f64` / :meth:`locate_u32` return
their indices in the float64 / uint32 views of the buffer.  The serializer leaves padding
bytes as it found them, so they may hold earlier messages' numbers; every sentinel is
therefore drawn once per process (a counter), and a value found twice is refused.  CDR
aligns an 8-byte field to 8 bytes from the start of the payload, which follows the 4-byte
encapsulation header; a 4-byte field to 4 bytes.
"""

import itertools

import numpy as np
from rclpy.serialization import serialize_message

#: CDR encapsulation header length (bytes before the payload).
HEADER = 4
_DRAWN = itertools.count()


#: Sentinel numbers wrap after this many (the seconds stay below 2**31).
_PERIOD = 50_000_000
#: Templates built before a sentinel collision is given up (see :func:`build`).
ATTEMPTS = 3


def _draw(count):
    start = next(_DRAWN)
    for _ in range(count - 1):
        next(_DRAWN)
    return np.arange(start, start + count) % _PERIOD


def build(make):
    """
    Return ``make()``, drawing fresh sentinels up to ATTEMPTS times.

    A sentinel's 4-byte word may equal a word of another field (a double's half) by
    chance; the template then refuses it (ValueError) and is built again.
    """
    for attempt in range(ATTEMPTS):
        try:
            return make()
        except ValueError:
            if attempt == ATTEMPTS - 1:
                raise
    return None


def sentinels_f64(count):
    """Return ``count`` float64 sentinels, none returned before in this process."""
    return -7.654321e12 - 1.25 * _draw(count)


def sentinel_seconds(count):
    """Return ``count`` (sec, nanosec) sentinels of a Time, none returned before."""
    k = _draw(count)
    return 1_987_000_000 + 3 * k, 987_600_000 + 7 * k


class CdrTemplate:
    """
    The CDR bytes of ``msg`` (``buffer``) with float64 and uint32 views (``f64``, ``u32``).

    ``f64[i]`` is the double at byte ``HEADER + 8 i``; ``u32[i]`` the 4-byte word at byte
    ``4 i``.
    """

    def __init__(self, msg):
        self.buffer = bytearray(serialize_message(msg))
        size = len(self.buffer)
        self.f64 = np.frombuffer(self.buffer, dtype='<f8', offset=HEADER,
                                 count=(size - HEADER) // 8)
        self.u32 = np.frombuffer(self.buffer, dtype='<u4', count=size // 4)

    @staticmethod
    def _locate(view, values, what):
        values = np.asarray(values).reshape(-1)
        order = np.argsort(view, kind='stable')
        found = np.searchsorted(view[order], values)
        found = np.minimum(found, len(view) - 1)
        idx = order[found]
        hits = view[idx] == values
        nxt = np.minimum(found + 1, len(view) - 1)
        unique = (found + 1 >= len(view)) | (view[order[nxt]] != values)
        if not (np.all(hits) and np.all(unique)):
            raise ValueError(f'{what}: a sentinel is missing or not unique in the template')
        return idx

    def locate_f64(self, values):
        """Return the ``f64`` indices of the doubles ``values`` (each present once)."""
        return self._locate(self.f64, np.asarray(values, dtype='<f8'), 'float64')

    def locate_u32(self, values):
        """Return the ``u32`` indices of the 4-byte words ``values`` (each present once)."""
        return self._locate(self.u32, np.asarray(values, dtype='<u4'), 'uint32')
