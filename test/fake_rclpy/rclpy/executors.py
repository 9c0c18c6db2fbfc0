# Copyright 2026 The katana_sm authors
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

"""rclpy.executors: a single-threaded executor over in-process subscriptions and timers."""

import time


class ExternalShutdownException(Exception):
    """Context has been shutdown."""


class SingleThreadedExecutor:
    def __init__(self, *, context=None):
        from rclpy import context as _context
        self.context = context or _context.default_context
        self._nodes = []

    def add_node(self, node):
        if node not in self._nodes:
            self._nodes.append(node)
        return True

    def remove_node(self, node):
        if node in self._nodes:
            self._nodes.remove(node)

    def get_nodes(self):
        return list(self._nodes)

    def _ready(self, now):
        for node in self._nodes:
            for sub in node.subscriptions:
                if sub.queue:
                    return sub
            for timer in node.timers:
                if not timer.is_canceled() and timer.due_ns <= now:
                    return timer
        return None

    def spin_once(self, timeout_sec=None):
        if not self.context.ok():
            raise ExternalShutdownException()
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        with self.context.wake:
            while True:
                ready = self._ready(time.monotonic_ns())
                if ready is not None or not self.context.ok():
                    break
                waits = [(t.due_ns - time.monotonic_ns()) * 1e-9 for n in self._nodes
                         for t in n.timers if not t.is_canceled()]
                if end is not None:
                    waits.append(end - time.monotonic())
                wait = min(waits) if waits else None
                if wait is not None and wait <= 0:
                    if end is not None and time.monotonic() >= end:
                        return
                    continue
                self.context.wake.wait(wait)
        if not self.context.ok():
            raise ExternalShutdownException()
        ready.execute()

    def spin(self):
        while self.context.ok():
            self.spin_once()

    def shutdown(self, timeout_sec=None):
        return True
