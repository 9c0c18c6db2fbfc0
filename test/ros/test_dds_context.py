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

"""The DDS backend's context: try_shutdown deletes what it made, at once."""

from katana_sm.ros import backend_dds, interface


def test_try_shutdown_releases_the_domain_for_a_new_context_in_this_process():
    # A new context on the same domain id needs the last one's participant and domain
    # deleted, not left to the garbage collector (a traceback may keep them alive).
    kept = []
    for round_ in range(3):
        interface.select_backend('dds')
        interface.init([f'reinit{round_}'])
        node = interface.Node(f'reinit{round_}')
        node.create_publisher('std_msgs/msg/String', 'reinit')
        kept.append(backend_dds.context())
        node.destroy_node()
        interface.try_shutdown()
        interface.try_shutdown()  # twice is harmless
        assert not backend_dds.ok()
    assert all(context.topics == {} for context in kept)
