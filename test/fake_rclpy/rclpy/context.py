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

"""rclpy.context: the process's init state and its in-process topic bus."""

import sys
import threading

from katana_sm.ros import names


class Context:
    def __init__(self):
        self._ok = False
        self.ros_args = names.RosArgs()
        self.wake = threading.Condition()
        self.subscriptions = []
        self._callbacks = []

    def init(self, args=None):
        if self._ok:
            raise RuntimeError('Context.init() must only be called once')
        self.ros_args = names.parse_ros_args(sys.argv if args is None else args)
        self.subscriptions = []
        self._ok = True

    def ok(self):
        return self._ok

    def shutdown(self):
        if not self._ok:
            raise RuntimeError('Context must be initialized before it can be shutdown')
        self.try_shutdown()

    def try_shutdown(self):
        if self._ok:
            self._ok = False
            for callback in self._callbacks:
                callback()
        with self.wake:
            self.wake.notify_all()

    def on_shutdown(self, callback):
        self._callbacks.append(callback)

    def get_domain_id(self):
        return 0


default_context = Context()
