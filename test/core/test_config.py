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

"""Configuration: overrides by dotted name, and errors that name the key."""

from katana_sm.core.config import as_dict, ConfigError, flat_names, override, parse_assignments
from katana_sm.core.dsm import DSMConfig
from katana_sm.experiments.toy import ToyExperimentConfig
import pytest


def test_override_parses_strings_by_field_type():
    cfg = override(ToyExperimentConfig(), {'dsm.vigilance': '0.05', 'toy.sweeps': '6',
                                           'dsm.respect_limits': 'true', 'seed': 3})
    assert cfg.dsm.vigilance == 0.05 and cfg.toy.sweeps == 6
    assert cfg.dsm.respect_limits is True and cfg.seed == 3


def test_the_as_group_is_reachable_by_its_public_name():
    cfg = override(ToyExperimentConfig(), {'as.update': 'recruit_only'})
    assert cfg.as_.update == 'recruit_only'
    assert 'as.update' in flat_names(cfg)
    assert 'as' in as_dict(cfg)


def test_nested_mappings_work_like_dotted_names():
    cfg = override(ToyExperimentConfig(), {'dsm': {'lms_rate': 0.0}})
    assert cfg.dsm.lms_rate == 0.0


@pytest.mark.parametrize('values, key', [
    ({'dsm.vigilanse': '0.1'}, 'dsm.vigilanse'),
    ({'nope': 1}, 'nope'),
    ({'dsm.vigilance': 'abc'}, 'dsm.vigilance'),
    ({'dsm.vigilance': '-0.1'}, 'dsm.vigilance'),
    ({'dsm.vigilance': 'nan'}, 'dsm.vigilance'),
    ({'dsm.select': 'greedy'}, 'dsm.select'),
    ({'toy.sweeps': '2.5'}, 'toy.sweeps'),
    ({'dsm': 3}, 'dsm'),
    ({'seed': {'a': 1}}, 'seed'),
    ({'sweep.thresholds': '0.1,2'}, 'sweep.thresholds'),
])
def test_a_bad_parameter_is_rejected_naming_it(values, key):
    with pytest.raises(ConfigError) as info:
        override(ToyExperimentConfig(), values)
    assert info.value.key == key
    assert key in str(info.value)


def test_direct_construction_validates_too():
    with pytest.raises(ConfigError, match='lms_rate'):
        DSMConfig(lms_rate=2.0)
    with pytest.raises(ConfigError, match='support_radius'):
        DSMConfig(support_radius=-0.1)


def test_assignments_need_an_equals_sign():
    assert parse_assignments(['a.b=1', 'c = x']) == {'a.b': '1', 'c': 'x'}
    with pytest.raises(ConfigError, match='key=value'):
        parse_assignments(['dsm.vigilance'])


def test_tuples_parse_from_comma_lists():
    cfg = override(ToyExperimentConfig(), {'sweep.thresholds': '0.1, 0.2'})
    assert cfg.sweep.thresholds == (0.1, 0.2)


def test_config_differences_names_every_differing_key_with_both_values():
    from katana_sm.core.config import config_differences
    from katana_sm.core.dsm import DSMConfig

    assert config_differences(DSMConfig(), DSMConfig()) == []
    declared, stored = DSMConfig(vigilance=0.003), DSMConfig(vigilance=0.05, lms_rate=0.2)
    assert config_differences(declared, stored, 'dsm.') == [
        ('dsm.vigilance', 0.003, 0.05), ('dsm.lms_rate', 0.1, 0.2)]
