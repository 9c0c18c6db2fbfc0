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

"""The controller's cycle: forward and learn when babbling, act when reaching."""

from katana_sm.core.config import ConfigError
from katana_sm.core.controller import ControllerConfig, ControllerCore
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def core(**kw):
    body = ToyArm()
    kw.setdefault('speed_limits', (2.0,))
    # The toy's one joint is all its arm controller owns.
    kw.setdefault('joints', body.space.joint_names)
    return body, ControllerCore(DynamicSensoryMotor(body.space, DSMConfig(vigilance=0.01)),
                                ControllerConfig(**kw), realtime=False)


def test_babbling_commands_are_forwarded_and_learned_from():
    body, ctl = core()
    ctl.set_phase('babble')
    theta = np.array([0.2])
    for _ in range(5):
        out = ctl.step(theta, body.forward(theta), babble=[1.0])
        assert out.tolist() == [1.0]
        theta = body.step(theta, out)
    assert ctl.model.n_neurons >= 1


def test_babbling_commands_beyond_a_step_are_forwarded_and_learned_as_a_step():
    body, ctl = core()
    ctl.set_phase('babble')
    seen = []
    ctl.model.learn = lambda theta, command, x: seen.append(list(command))
    for babble, sent in (([7.5], [1.0]), ([-3.0], [-1.0]), ([0.25], [0.25])):
        assert ctl.step(np.array([0.2]), body.forward([0.2]), babble=babble).tolist() == sent
    assert seen == [[1.0], [-1.0], [0.25]]


def test_reaching_uses_the_model_and_does_not_learn():
    body, ctl = core()
    ctl.set_phase('babble')
    theta = np.array([0.2])
    for _ in range(30):
        theta = body.step(theta, ctl.step(theta, body.forward(theta), babble=[1.0]))
    n = ctl.model.n_neurons
    ctl.set_phase('reach')
    out = ctl.step(theta, body.forward(theta), x_target=[0.01])
    assert out.tolist() == [-1.0]
    assert ctl.model.n_neurons == n


def test_a_cycle_without_its_input_sends_nothing():
    body, ctl = core()
    assert ctl.step([0.5], [0.25], babble=[1.0]) is None  # no phase yet
    ctl.set_phase('reach')
    assert ctl.step([0.5], [0.25]) is None
    ctl.set_phase('babble')
    assert ctl.step([0.5], [0.25], x_target=[0.3]) is None


def test_commands_convert_to_the_three_interfaces():
    body, ctl = core(rate_hz=50.0)
    assert ctl.to_velocity([0.5], [1.0]).tolist() == pytest.approx([0.5])
    assert ctl.to_position([0.995], [1.0]).tolist() == [1.0]
    goal, horizon = core(interface='trajectory', trajectory_horizon_s=0.2,
                         rate_hz=50.0)[1].to_trajectory([0.5], [-1.0])
    assert (goal.tolist(), horizon) == (pytest.approx([0.4]), 0.2)  # ten steps in 0.2 s


def test_bad_controller_parameters_name_the_key():
    with pytest.raises(ConfigError, match="'interface'"):
        ControllerConfig(interface='torque')
    with pytest.raises(ConfigError, match="'phase'"):
        core()[1].set_phase('sleep')


def test_taking_the_tool_breaks_the_stream_but_an_evaluation_does_not():
    body, ctl = core()
    ctl.set_phase('babble')
    ctl.step([0.2], body.forward([0.2]), babble=[1.0])
    ctl.set_phase('reach')
    ctl.set_phase('babble')
    assert ctl.model._prev is not None
    ctl.set_phase('tool')
    assert ctl.model._prev is None and ctl.tool_on


# -- safety: what the controller sends whatever the arm does ------------------------------

def katana_core(step=0.01, realtime=True, **kw):
    from katana_sm.core.katana import JOINT_NAMES, katana_space
    return ControllerCore(DynamicSensoryMotor(katana_space(step), DSMConfig()),
                          ControllerConfig(**kw), realtime=realtime, joint_names=JOINT_NAMES)


@pytest.mark.parametrize('step, rate, speed', [(0.5, 100.0, 50.0), (0.01, 1000.0, 10.0)])
def test_a_step_the_rate_would_send_faster_than_a_speed_limit_is_refused_naming_both(
        step, rate, speed):
    with pytest.raises(ConfigError, match='step') as info:
        katana_core(step, rate_hz=rate)
    text = str(info.value)
    assert f'step {step:g} rad x controller.rate_hz {rate:g} = {speed:g} rad/s' in text
    # The shoulder's published speed limit, 1.190799 rad/s, as the message prints it.
    assert 'katana_motor2_lift_joint (1.1908 rad/s, controller.speed_limits)' in text


def test_a_trajectory_point_too_close_for_its_steps_is_refused_naming_the_horizon():
    with pytest.raises(ConfigError, match='trajectory_horizon_s'):
        # One step of 0.05 rad in 0.01 s is 5 rad/s.
        katana_core(0.05, interface='trajectory', rate_hz=10.0, trajectory_horizon_s=0.01)


def test_bad_safety_parameters_are_refused_naming_them():
    with pytest.raises(ConfigError, match="'speed_limits'"):
        ControllerConfig(speed_limits=(1.0, -1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="'speed_limits'"):
        katana_core(speed_limits=(2.0, 2.0))          # one per joint
    with pytest.raises(ConfigError, match="'input_timeout_s'.*two control periods"):
        ControllerConfig(rate_hz=100.0, input_timeout_s=0.015)
    assert ControllerConfig(rate_hz=7.0).timeout_s == pytest.approx(10 / 7.0)


def test_no_velocity_exceeds_a_speed_limit_whatever_is_asked():
    ctl = katana_core(speed_limits=(0.5, 0.5, 0.5, 0.5), rate_hz=50.0)
    theta = np.zeros(4)
    for velocity in ([100.0, -100.0, 0.3, -0.7], [1e9, 1e9, -1e9, -1e9]):
        sent = ctl.guard.velocity(theta, velocity)
        assert np.all(np.abs(sent) <= 0.5)
    assert ctl.to_velocity(theta, [1.0, -1.0, 0.0, 1.0]).tolist() == [0.5, -0.5, 0.0, 0.5]


def test_in_lock_step_a_joint_reaches_its_limit_and_is_pushed_no_further():
    ctl = katana_core(realtime=False)
    high = np.asarray(ctl.model.space.joint_high)
    low = np.asarray(ctl.model.space.joint_low)
    theta = high - np.array([0.004, 0.0, 0.02, -0.01])  # short of, at, far from, beyond
    v = ctl.to_velocity(theta, np.ones(4))
    assert theta[0] + v[0] * 0.01 == pytest.approx(high[0])  # lands on it, as the harness
    assert v[1] == 0.0 and v[2] == pytest.approx(1.0) and v[3] == 0.0
    back = ctl.to_velocity(theta, -np.ones(4))               # leaving a limit is allowed
    assert np.all(back == -1.0)
    assert ctl.to_velocity(low, -np.ones(4)).tolist() == [0.0] * 4


def forward_controller_arm(ctl, theta, commands, rng, state_lag=(0, 1), apply_lag=(0, 1)):
    """
    Run a controller against a hold-last arm that clamps nothing; return every posture.

    Each period the arm publishes its state; the controller sees it ``state_lag``
    periods late (drawn per cycle) and its command takes effect ``apply_lag`` periods
    later than the next tick (drawn): what a loaded real-time graph does.
    """
    dt = ctl.config.period_s
    held = np.zeros_like(theta)
    states = [theta.copy()]
    pending = []          # (tick it takes effect, velocity), in the order sent
    for tick, command in enumerate(commands):
        seen = max(0, len(states) - 1 - int(rng.integers(*state_lag, endpoint=True)))
        age = (len(states) - 1 - seen) * dt
        v = ctl.to_velocity(states[seen], command(states[seen]) if callable(command)
                            else command, state_age_s=age)
        # Messages arrive in the order they were sent.
        lands = tick + 1 + int(rng.integers(*apply_lag, endpoint=True))
        pending.append((max([lands] + [p[0] for p in pending]), v))
        while pending and pending[0][0] <= tick + 1:
            held = pending.pop(0)[1]
        theta = theta + held * dt
        states.append(theta.copy())
    return np.array(states)


def test_in_real_time_a_joint_pushed_at_its_limit_never_passes_it_however_late_the_commands():
    ctl = katana_core()
    space = ctl.model.space
    high, low = np.asarray(space.joint_high), np.asarray(space.joint_low)
    rng = np.random.default_rng(3)
    start = high - np.array([0.05, 0.1, 0.001, 0.3])
    push = [np.array([1.0, 1.0, 1.0, 1.0])] * 400
    states = forward_controller_arm(ctl, start.copy(), push, rng)
    assert np.all(states <= high + 1e-12), (states.max(axis=0) - high)
    # It does get there: within half a step of the limit, where babbling bounces.
    assert np.all(states[-1] >= high - 0.005)
    states = forward_controller_arm(ctl, low + 0.02, [-np.ones(4)] * 400, rng)
    assert np.all(states >= low - 1e-12)


def test_in_real_time_random_babbling_into_the_limits_never_passes_them():
    from katana_sm.core.babbling import BabblingConfig, RandomBabbling

    ctl = katana_core()
    space = ctl.model.space
    high, low = np.asarray(space.joint_high), np.asarray(space.joint_low)
    rng = np.random.default_rng(0)
    babbling = RandomBabbling(space, np.random.default_rng(1), BabblingConfig(hold_max=400))
    # The babbling takes a joint within half a step of a limit to be at it, as the node.
    near = 0.005

    def command(theta):
        return babbling.command(np.where(theta >= high - near, high,
                                         np.where(theta <= low + near, low, theta)))
    states = forward_controller_arm(ctl, high - 0.02, [command] * 5000, rng)
    assert np.all(states <= high + 1e-12) and np.all(states >= low - 1e-12)
    assert babbling.bounces > 20          # it did go to the limits, again and again


def test_positions_stay_within_the_limits_and_a_speed_limits_reach():
    ctl = katana_core(interface='position')
    high = np.asarray(ctl.model.space.joint_high)
    theta = high - np.array([0.005, 0.0, 0.5, -0.2])       # the last one beyond its limit
    goal = ctl.guard.position(theta, theta + 10.0, 0.01)
    assert np.all(goal <= high)
    assert np.all(goal - theta <= np.asarray(ctl.config.speed_limits) * 0.01 + 1e-12)
    assert goal[1] == high[1] and goal[3] == high[3]       # at it: stays; beyond: back in


def test_a_controller_stops_the_arm_when_no_command_was_sent_for_the_timeout():
    ctl = katana_core(rate_hz=100.0, input_timeout_s=0.2)
    assert not ctl.stop_due(100.0)                         # never sent: nothing to stop
    ctl.sent(10.0)
    assert not ctl.stop_due(10.2)
    assert ctl.stop_due(10.2001)
    # Checked every period, the stop goes out at most timeout + one period after.
    checks = 10.0 + 0.0037 + 0.01 * np.arange(100)
    first = next(t for t in checks if ctl.stop_due(t))
    assert 10.2 < first <= 10.2 + 0.01
    ctl.sent(first, stop=True)
    assert not ctl.stop_due(first + 10.0) and not ctl.moving


@pytest.mark.parametrize('interface', ['velocity', 'position', 'trajectory'])
def test_the_stop_is_zero_velocity_or_the_posture_held(interface):
    ctl = katana_core(interface=interface)
    theta = np.array([0.1, 0.5, -0.2, 0.3])
    ctl.to_velocity(theta, np.ones(4))
    stop = ctl.stop(theta)
    if interface == 'velocity':
        assert stop.tolist() == [0.0] * 4 and ctl.guard.held.tolist() == [0.0] * 4
    else:
        assert stop.tolist() == theta.tolist()
        assert ctl.stop(None) is None


def test_the_guard_runs_on_under_the_velocity_amended_to_not_the_one_it_returned():
    from katana_sm.core.controller import CommandGuard
    low, high, speed = np.array([-1.0]), np.array([1.0]), np.array([2.0])
    theta = np.array([0.97])

    def guard():
        return CommandGuard(low, high, speed, 0.01, realtime=True)

    amended = guard()
    assert amended.velocity(theta, [2.0])[0] > 0.0
    amended.amend([0.0])  # what was sent instead: nothing
    # So the arm is not running on towards the limit: as much room as a still arm has.
    assert amended.velocity(theta, [2.0])[0] == guard().velocity(theta, [2.0])[0]
