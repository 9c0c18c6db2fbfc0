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

"""
One participant of a roll call: says its name on ``/roll_call`` until it has heard all.

``roll_call.py NAME COUNT TIMEOUT_S``: publishes NAME at 20 Hz, listens, and prints one
JSON line ``{"name": ..., "heard": [...]}`` once it has heard COUNT names (itself
included) and then for another second (so that the others hear it too), or at TIMEOUT_S.
"""

import json
import sys
import time

from katana_sm.ros.interface import Node, run, shutdown


class RollCall(Node):

    def __init__(self, name, count, timeout_s):
        super().__init__(name)
        self.String = self.message_type('std_msgs/msg/String')
        self.pub = self.create_publisher(self.String, '/roll_call')
        self.create_subscription(self.String, '/roll_call', self.on_name, depth=100)
        self.heard = set()
        self.count = count
        self.end = time.monotonic() + timeout_s
        self.complete_at = None
        self.create_timer(0.05, self.on_tick)

    def on_name(self, message):
        self.heard.add(message.data)
        if len(self.heard) >= self.count and self.complete_at is None:
            self.complete_at = time.monotonic()

    def on_tick(self):
        self.pub.publish(self.String(data=self.name))
        now = time.monotonic()
        if now > self.end or (self.complete_at is not None and now > self.complete_at + 1.0):
            print(json.dumps({'name': self.name, 'heard': sorted(self.heard)}), flush=True)
            shutdown()


def main(argv):
    name, count, timeout_s = argv[0], int(argv[1]), float(argv[2])
    run(lambda: RollCall(name, count, timeout_s), [sys.argv[0]])


if __name__ == '__main__':
    main(sys.argv[1:])
