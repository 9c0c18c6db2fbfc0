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

"""What a viewer is shown of an arm (katana_sm.core.view), without ROS."""

from katana_sm.core.config import ConfigError
from katana_sm.core.katana import DEFAULT_TOOL_LENGTH_M, JOINT_HIGH, JOINT_LOW, KatanaArm
from katana_sm.core.view import (arm_offsets, ArmScene, learned_shapes, parse_record, record,
                                 ViewConfig)
import numpy as np
import pytest

MID = 0.5 * (np.array(JOINT_LOW) + np.array(JOINT_HIGH))


def test_the_arms_stand_in_a_centred_row_the_first_at_plus_y():
    np.testing.assert_allclose(arm_offsets(3, 2.0), [[0, 2, 0], [0, 0, 0], [0, -2, 0]])
    np.testing.assert_allclose(arm_offsets(2, 1.5), [[0, 0.75, 0], [0, -0.75, 0]])
    with pytest.raises(ConfigError, match='spacing_m'):
        arm_offsets(3, -1.0)


@pytest.mark.parametrize('key, value', [('offset', (0.0, 1.0)), ('offset', (0.0, 'x', 1.0)),
                                        ('frame_id', '/world'), ('rate_hz', -1.0)])
def test_a_bad_view_parameter_is_refused_naming_it(key, value):
    with pytest.raises(ConfigError, match=f"'{key}'"):
        ViewConfig(**{key: value})


def test_a_record_reads_back_and_refuses_a_space():
    text = record(model='DSM', step=200, tool=True, error_m=0.0123)
    assert parse_record(text) == {'model': 'DSM', 'step': '200', 'tool': '1',
                                  'error_m': '0.0123'}
    with pytest.raises(ValueError, match='no spaces'):
        record(model='two words')


def scene():
    return ArmScene(KatanaArm(), DEFAULT_TOOL_LENGTH_M, 'AS', 'tab:blue')


def test_a_stop_is_shown_with_the_first_sample_at_or_after_its_stamp():
    view = scene()
    view.start(step=200, tool=False, n_stops=2)
    arm = view.arm
    target = np.array([0.3, 0.0, 0.5])
    thetas = [MID + 0.01 * k for k in range(4)]
    for k, theta in enumerate(thetas[:2]):
        assert view.sample(theta, arm.forward(theta), 100 + 10 * k, target) == []
    # The stop's stamp (115) has no sample yet: it waits for the next one (120).
    assert view.stop(0, 115, target) == []
    done = view.sample(thetas[2], arm.forward(thetas[2]), 120, target)
    assert [s.index for s in done] == [0] and done[0].sample_ns == 120
    assert done[0].error_m == pytest.approx(np.linalg.norm(arm.forward(thetas[2]) - target),
                                            abs=1e-12)
    shapes = {s.ns: s for s in view.stop_shapes(done[0])}
    # The arm's line strip runs base, shoulder, elbow, wrist, hand.
    np.testing.assert_allclose(shapes['stop_arm'].points[-1], arm.forward(thetas[2]),
                               atol=1e-12)
    assert len(shapes['stop_arm'].points) == 5
    np.testing.assert_allclose(shapes['stops'].points, [arm.forward(thetas[2]), target])
    assert parse_record(shapes['stop_arm'].text)['stop'] == '0'
    # A stop no sample comes for is counted, not drawn.
    view.stop(1, 500, target)
    paths = {s.ns: s for s in view.end()}
    assert view.unresolved == 1
    assert len(paths['hand_path'].points) == 3 and len(paths['target_path'].points) == 3


def test_a_stop_just_before_the_end_is_measured_by_the_last_sample_within_the_tolerance():
    view = scene()
    view.start(step=200, tool=False, n_stops=3)
    arm = view.arm
    target = np.array([0.3, 0.0, 0.5])
    last = MID + 0.02
    view.sample(MID, arm.forward(MID), 100_000_000, target)
    view.sample(last, arm.forward(last), 200_000_000, target)
    # The task's end follows its last stops before a sample after them comes.
    assert view.stop(0, 230_000_000, target) == []
    assert view.stop(1, 200_000_000 + 60_000_000, target) == []
    done = view.settle(tolerance_s=0.05)
    assert [s.index for s in done] == [0] and done[0].sample_ns == 200_000_000
    assert done[0].error_m == pytest.approx(np.linalg.norm(arm.forward(last) - target),
                                            abs=1e-12)
    assert [s.index for s in view.stops] == [0]
    view.end()
    # The stop 60 ms after the last sample is beyond the tolerance: counted, not drawn.
    assert view.unresolved == 1
    assert view.settle() == []


def test_the_tool_phase_lengthens_the_arm_drawn():
    view = scene()
    view.sample(MID, [0, 0, 0], 1)
    before = view.live_shapes()[1].points[-1]
    view.set_phase('tool')
    after = view.live_shapes()[1].points[-1]
    assert np.linalg.norm(after - before) == pytest.approx(DEFAULT_TOOL_LENGTH_M, abs=1e-12)


def test_learned_clouds_keep_each_layers_share_of_the_points_allowed():
    rng = np.random.default_rng(0)
    layers = [('a', rng.normal(size=(300, 3))), ('b', rng.normal(size=(100, 3)))]
    shapes = learned_shapes(layers, 'tab:green', 40, model='DSM', step=0)
    assert [len(s.points) for s in shapes] == [30, 10]
    assert [parse_record(s.text)['neurons'] for s in shapes] == ['300', '100']
    # Several layers take a colour each; one layer takes the strategy's.
    assert shapes[0].colour != shapes[1].colour
    (one,) = learned_shapes(layers[:1], 'tab:green', 1000)
    assert one.colour[:3] == pytest.approx((0.173, 0.627, 0.173))
    np.testing.assert_array_equal(one.points, layers[0][1])
