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

"""A node that republishes every message type it gets on ``ping/<type>`` to ``pong/<type>``."""

import sys

from katana_sm.ros.interface import Node, run
from katana_sm.ros.msg import all_types


def topic_suffix(ros_name):
    package, _, type_name = ros_name.split('/')
    return f'{package}_{type_name}'


class EchoPeer(Node):

    def __init__(self):
        super().__init__('echo_peer')
        self.pubs = {}
        for ros_name in all_types():
            suffix = topic_suffix(ros_name)
            self.pubs[ros_name] = self.create_publisher(ros_name, f'pong/{suffix}')
            self.create_subscription(ros_name, f'ping/{suffix}', self.pubs[ros_name].publish)
        self.logger.info('ready')


def main(args=None):
    run(EchoPeer, args)


if __name__ == '__main__':
    sys.exit(main())
