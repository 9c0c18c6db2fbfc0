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
Every DDS test runs on loopback, on a domain id of its own.

The domain id comes from the pid (100..232, clear of the default 0 and of ROS's
usual small ids) so parallel test runs do not see each other. ``KATANA_SM_DDS_RANGE``
is removed and the Fast DDS loopback profile set, so every child process, which
inherits the environment, stays on ``lo``.
"""

import sys

from katana_sm.ros import dds_config
import pytest
from ros_support import TEST_DOMAIN_ID


@pytest.fixture(autouse=True)
def loopback_test_domain():
    """
    Pin ROS_DOMAIN_ID and the loopback configuration for each test, then restore them.

    Per test, not per session: a module fixture of another folder that pins its own
    domain (the node tests') may still be set up when these run (under pytest-xdist a
    worker tears a module down only when its next test is known), and restores what it
    found when it ends; per session, these tests would then see that domain or none.
    """
    with dds_config.loopback_environment(TEST_DOMAIN_ID) as domain:
        yield domain


@pytest.fixture
def python():
    return sys.executable
