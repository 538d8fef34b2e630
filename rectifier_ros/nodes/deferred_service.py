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
A service whose answer is sent later, from another callback, without blocking the executor.

rclpy's executor calls a service's callback and then ``send_response(response, header)``
with the response the callback returned.  A callback that must wait for work done
elsewhere (a plan in the planner's worker thread) would block the executor; a coroutine
callback does not block, but rclpy's executors resume a pending task in every iteration,
so the executor would spin without sleeping for as long as it waits.  Here the callback
returns at once and :class:`DeferredService` holds the (response, header) pair that the
executor hands to ``send_response``; :meth:`Reply.send`, called later in the executor's
thread, fills the response and sends it.  A reply sent before the executor hands the
pair over (work that finished within the callback) is sent when it arrives.
"""


class Reply:
    """The pending answer of one request: :meth:`send` it once."""

    def __init__(self, service, response):
        """Hold ``response`` (the executor's) for ``service``."""
        self._service = service
        self._response = response
        self._header = None
        self._ready = False
        self.sent = False

    def send(self, fill):
        """Call ``fill(response)`` and send the answer (once; later calls do nothing)."""
        if self._ready or self.sent:
            return
        fill(self._response)
        self._ready = True
        self._flush()

    def _attach(self, header):
        self._header = header
        self._flush()

    def _flush(self):
        if self._ready and self._header is not None and not self.sent:
            self.sent = True
            self._service.send_now(self._response, self._header)


class DeferredService:
    """
    ``node.create_service`` whose callback ``on_request(request, reply)`` answers later.

    ``on_request`` gets the request and a :class:`Reply`; it calls ``reply.send(fill)``
    when the answer is known, in the executor's thread (now or from a later callback).
    """

    def __init__(self, node, srv_type, name, on_request, **kwargs):
        """Create the service (``kwargs`` go to ``create_service``)."""
        self._on_request = on_request
        self._held = {}
        self.service = node.create_service(srv_type, name, self._callback, **kwargs)
        self._send = self.service.send_response
        # The executor sends what the callback returned through this attribute.
        self.service.send_response = self._hold

    def _callback(self, request, response):
        reply = Reply(self, response)
        self._held[id(response)] = reply
        self._on_request(request, reply)
        return response

    def _hold(self, response, header):
        reply = self._held.pop(id(response), None)
        if reply is None:
            self._send(response, header)
        else:
            reply._attach(header)

    def send_now(self, response, header):
        """Send ``response`` to the request of ``header`` (the service's own sender)."""
        self._send(response, header)
