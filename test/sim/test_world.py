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

"""The pybullet Katana: kinematics, limits, speed clamp, sag, instances, determinism."""

from katana_sm.core.config import ConfigError
from katana_sm.core.katana import KatanaArm
from katana_sm.sim.world import PybulletKatana
import numpy as np
import pytest
from test_description import closed_form_tcp, LOWER, LOWER_400, SPEED, UPPER, UPPER_400


@pytest.fixture
def world():
    with PybulletKatana() as w:
        yield w


@pytest.mark.parametrize('variant', [300, 400])
@pytest.mark.parametrize('tool_length', [0.0, 0.15])
def test_simulated_tcp_is_where_the_kinematic_model_puts_it(tool_length, variant):
    # pybullet keeps link poses in single precision: 3e-8 to 6e-8 m off here.
    rng = np.random.default_rng(0)
    arm = KatanaArm(tool_length, variant=variant)
    with PybulletKatana(tool_length=tool_length, variant=variant) as w:
        np.testing.assert_array_equal(w.joint_lower, arm.space.joint_low)
        np.testing.assert_array_equal(w.joint_upper, arm.space.joint_high)
        for q in rng.uniform(arm.space.joint_low, arm.space.joint_high, (50, 4)):
            w.reset(q)
            assert np.allclose(w.joint_positions(), q, rtol=0, atol=1e-12)
            assert np.linalg.norm(w.tcp_position() - arm.forward(q)) < 1e-6


def test_the_400_world_has_its_own_limits_and_an_unknown_variant_is_refused():
    with PybulletKatana(variant=400) as w:
        w.reset([-3.04, 2.19, 0.0, 0.0])  # within the 400's limits, beyond the 300's
        np.testing.assert_allclose(w.joint_positions(), [-3.04, 2.19, 0.0, 0.0], atol=1e-12)
        w.reset([-4.0, 3.0, 0.0, 0.0])
        np.testing.assert_allclose(w.joint_positions()[:2], [LOWER_400[0], UPPER_400[1]],
                                   atol=1e-12)
    with pytest.raises(ConfigError, match="'variant'"):
        PybulletKatana(variant='450')


def test_arm_never_leaves_its_joint_limits_when_driven_past_them(world):
    lower, upper = np.array(LOWER), np.array(UPPER)
    for sign in (1.0, -1.0):
        world.reset([0.0, 1.0, 0.0, 0.0])
        world.set_joint_velocities(sign * np.array([10.0, 10.0, 10.0, 10.0]))
        for _ in range(240 * 4):
            world.step()
            q = world.joint_positions()
            assert np.all(q >= lower - 2e-3) and np.all(q <= upper + 2e-3)
        assert np.allclose(q, upper if sign > 0 else lower, atol=2e-3)


def test_joint_speeds_stay_within_the_speed_limits_whatever_the_command(world):
    world.reset([0.0, 0.3, 0.0, 0.0])
    rng = np.random.default_rng(1)
    fastest = np.zeros(4)
    for _ in range(20):
        world.set_joint_velocities(rng.uniform(-20.0, 20.0, 4))
        for _ in range(24):
            world.step()
            fastest = np.maximum(fastest, np.abs(world.joint_velocities()))
    # Clamped to the limit, within the solver's residual.
    assert np.all(fastest <= np.array(SPEED) * 1.01)
    assert np.all(fastest >= np.array(SPEED) * 0.95)


def test_velocity_command_is_followed_at_its_speed(world):
    world.reset([0.0, 0.5, 0.0, 0.0])
    world.set_joint_velocities([0.5, 0.4, -0.3, 0.2])
    world.advance(1.0)
    assert np.allclose(world.joint_positions(), [0.5, 0.9, -0.3, 0.2], atol=2e-3)


def test_stopped_arm_holds_its_posture_against_gravity(world):
    world.reset([0.0, 0.0, 0.0, 0.0])  # stretched out horizontally: the worst torque
    world.advance(2.0)
    assert np.all(np.abs(world.joint_positions()) < 2e-3)
    world.set_joint_velocities([0.0, 0.8, 0.0, 0.0])
    world.advance(0.5)
    world.stop()
    held = world.joint_positions()
    world.advance(2.0)
    assert np.all(np.abs(world.joint_positions() - held) < 2e-3)


def test_small_motor_torques_let_the_arm_sag():
    with PybulletKatana(max_torques=[15.0, 1.0, 1.0, 1.0]) as weak:
        weak.reset([0.0, 0.5, 0.0, 0.0])
        weak.advance(1.0)
        q = weak.joint_positions()
        assert q[1] < 0.5 - 0.3  # the shoulder fell
        assert np.all(q >= np.array(LOWER) - 2e-3)  # but not through its limit


def test_several_worlds_coexist_without_sharing_state():
    with PybulletKatana() as a, PybulletKatana(tool_length=0.15) as b:
        assert a.client._client != b.client._client
        a.reset([0.5, 0.5, 0.5, 0.5])
        b.reset([-1.0, 1.0, -0.5, 0.2])
        b.set_joint_velocities([0.3, 0.0, 0.0, 0.0])
        b.advance(0.5)
        assert np.allclose(a.joint_positions(), [0.5, 0.5, 0.5, 0.5], atol=1e-9)
        assert np.linalg.norm(a.tcp_position() - closed_form_tcp([0.5] * 4)) < 1e-4
        assert b.joint_positions()[0] == pytest.approx(-0.85, abs=2e-3)
        a.place_ball([0.3, 0.2, 0.1])
        assert not np.allclose(b.ball_position(), [0.3, 0.2, 0.1])
        rgb_a, _ = a.render()
        rgb_b, _ = b.render()
        assert not np.array_equal(rgb_a, rgb_b)


def _run(seed):
    rng = np.random.default_rng(seed)
    with PybulletKatana() as w:
        w.reset(rng.uniform(LOWER, UPPER) * 0.5)
        w.place_ball(rng.uniform([-0.4, -0.4, 0.1], [0.4, 0.4, 0.6]))
        trajectory = []
        for _ in range(10):
            w.set_joint_velocities(rng.uniform(-1.0, 1.0, 4))
            w.advance(0.1)
            trajectory.append(np.concatenate([w.joint_positions(), w.joint_velocities()]))
        rgb, depth = w.render()
    return np.array(trajectory), rgb, depth


def test_same_seed_and_commands_give_identical_trajectories_and_images():
    first, second, other = _run(7), _run(7), _run(8)
    for x, y in zip(first, second):
        assert np.array_equal(x, y)
    assert not np.array_equal(first[0], other[0])


def test_bad_commands_are_rejected_naming_the_argument(world):
    with pytest.raises(ValueError, match='velocities must have 4'):
        world.set_joint_velocities([1.0, 2.0])
    with pytest.raises(ValueError, match='velocities must be finite'):
        world.set_joint_velocities([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match='position must have 3'):
        world.place_ball([0.0, 0.0])
    with pytest.raises(ValueError, match='max_torques'):
        PybulletKatana(max_torques=[1.0, 1.0])


def test_reset_clamps_a_posture_outside_the_limits(world):
    world.reset([5.0, -1.0, 0.0, 3.0])
    assert np.allclose(world.joint_positions(), [UPPER[0], LOWER[1], 0.0, UPPER[3]])


def test_a_tool_added_mid_run_moves_the_tcp_and_keeps_the_posture(world):
    q = [0.4, 0.7, -0.3, 0.5]
    world.reset(q)
    world.set_tool(0.15)
    assert np.allclose(world.joint_positions(), q, atol=1e-12)
    assert np.linalg.norm(world.tcp_position() - closed_form_tcp(q, 0.15)) < 1e-4
    world.set_joint_velocities([0.2, 0.0, 0.0, 0.0])
    world.advance(0.5)
    assert world.joint_positions()[0] == pytest.approx(0.5, abs=2e-3)
    world.set_tool(0.0)
    assert np.linalg.norm(world.tcp_position() - closed_form_tcp(world.joint_positions())) < 1e-4
    with pytest.raises(ValueError, match='tool_length'):
        world.set_tool(-1.0)
