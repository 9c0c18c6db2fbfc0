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

"""Stand-in for ``launch_ros.actions``: ``Node`` keeps its keyword arguments."""


class Node:
    """A node action, as ``launch_ros.actions.Node`` takes it."""

    def __init__(self, *, executable, package=None, name=None, namespace=None,
                 parameters=None, remappings=None, arguments=None, output='log', **kwargs):
        self.executable = executable
        self.package = package
        self.name = name
        self.namespace = namespace
        self.parameters = list(parameters or [])
        self.remappings = list(remappings or [])
        self.arguments = arguments
        self.output = output
        self.extra = kwargs
