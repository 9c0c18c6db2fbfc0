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

"""The arm's configuration (ArmConfig): its variant, its geometry, the keys it refuses."""

from katana_sm.core.config import ConfigError, override
from katana_sm.core.defaults import ArmConfig
from katana_sm.core.katana import KATANA_LINKS_M, KatanaArm, VARIANTS
import pytest


def test_an_unknown_variant_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match=r"'arm.variant'.*300, 400.*'450'"):
        KatanaArm(variant='450')
    # The command line's text names the variant too.
    assert override(ArmConfig(), {'variant': '400'}).variant == 400
    with pytest.raises(ConfigError, match=r"'arm.variant'.*expected an integer, got 'big'"):
        override(ArmConfig(), {'variant': 'big'}, prefix='arm.')
    with pytest.raises(ConfigError, match=r"'arm.variant'"):
        override(ArmConfig(), {'variant': '6m90'}, prefix='arm.')


def test_the_arm_config_builds_its_variant_and_takes_a_geometry_on_top():
    assert ArmConfig().body().links == KATANA_LINKS_M
    large = override(ArmConfig(), {'variant': 400}).body()
    assert large.variant.name == 400 and large.links[2] == 0.191
    # A link length of 0 is the variant's; another one changes that link only.
    custom = override(ArmConfig(), {'variant': 400, 'hand_m': '0.25'})
    assert custom.links == (0.2015, 0.19, 0.191, 0.25)
    assert custom.body().space.joint_high == VARIANTS[400].joint_high
    with pytest.raises(ConfigError, match=r"'arm.forearm_m'"):
        override(ArmConfig(), {'forearm_m': '-0.1'}, prefix='arm.')
