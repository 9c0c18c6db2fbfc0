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

"""Checkpoints: exact round trips, atomic writes, and refusals that name the file."""

import os
import zipfile

from katana_sm.core import checkpoint
from katana_sm.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from katana_sm.core.dsm import DSMConfig
from katana_sm.core.katana import arm_record, JOINT_CONVENTION, KatanaArm
from katana_sm.core.models import build_model
import numpy as np
import pytest


def trained(name, body, seed=0):
    rng = np.random.default_rng(seed)
    model = build_model(name, body.space, DSMConfig(vigilance=0.01) if name == 'DSM' else None,
                        rng=np.random.default_rng(seed + 1))
    theta = body.mid_posture()
    for t in range(400):
        command = rng.integers(-1, 2, body.n_joints).astype(float)
        model.learn(theta, command, body.forward(theta))
        theta = body.step(theta, command)
    model.act(theta, body.forward(theta), body.forward(body.mid_posture()))
    return model, theta


def continue_run(model, body, theta, seed=5):
    rng = np.random.default_rng(seed)
    out = []
    target = body.forward(body.mid_posture() + 0.1)
    for _ in range(50):
        command = rng.integers(-1, 2, body.n_joints).astype(float)
        model.learn(theta, command, body.forward(theta))
        out.append(model.act(theta, body.forward(theta), target))
        theta = body.step(theta, command)
    return np.array(out)


@pytest.mark.parametrize('name', ['AS', 'DSM', 'RL'])
def test_a_model_round_trips_exactly_and_behaves_the_same_afterwards(tmp_path, linear_body,
                                                                     name):
    model, theta = trained(name, linear_body)
    path = tmp_path / f'{name}.npz'
    save_checkpoint(path, model)
    restored = load_checkpoint(path, expected_model=name)
    a, b = model.state_dict(), restored.state_dict()
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert restored.n_neurons == model.n_neurons
    np.testing.assert_array_equal(continue_run(model, linear_body, theta),
                                  continue_run(restored, linear_body, theta))


def test_a_checkpoint_is_plain_npz_without_pickle(tmp_path, linear_body):
    model, _ = trained('DSM', linear_body)
    path = tmp_path / 'dsm.npz'
    save_checkpoint(path, model)
    with np.load(path, allow_pickle=False) as data:
        assert str(data['format']) == checkpoint.FORMAT
        assert all(data[k].dtype != object for k in data.files)


def test_a_truncated_checkpoint_is_refused_naming_the_file(tmp_path, linear_body):
    model, _ = trained('AS', linear_body)
    path = tmp_path / 'as.npz'
    save_checkpoint(path, model)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])
    with pytest.raises(CheckpointError) as info:
        load_checkpoint(path)
    assert str(path) in str(info.value)
    assert 'truncated' in str(info.value)


def test_a_checkpoint_of_another_model_is_refused(tmp_path, linear_body):
    model, _ = trained('AS', linear_body)
    path = tmp_path / 'as.npz'
    save_checkpoint(path, model)
    with pytest.raises(CheckpointError, match="holds model 'AS', expected 'DSM'"):
        load_checkpoint(path, expected_model='DSM')


def test_a_checkpoint_of_another_version_is_refused(tmp_path, linear_body, monkeypatch):
    model, _ = trained('DSM', linear_body)
    path = tmp_path / 'dsm.npz'
    monkeypatch.setattr(checkpoint, 'VERSION', 99)
    save_checkpoint(path, model)
    monkeypatch.setattr(checkpoint, 'VERSION', 1)
    with pytest.raises(CheckpointError, match='version 99'):
        load_checkpoint(path)


def test_a_file_that_is_not_a_checkpoint_is_refused(tmp_path):
    path = tmp_path / 'other.npz'
    np.savez(path, a=np.zeros(3))
    with pytest.raises(CheckpointError, match='not a katana_sm.checkpoint'):
        load_checkpoint(path)
    missing = tmp_path / 'missing.npz'
    with pytest.raises(CheckpointError, match='no such file'):
        load_checkpoint(missing)


def test_an_inconsistent_state_is_refused(tmp_path, linear_body):
    model, _ = trained('DSM', linear_body)
    state = model.state_dict()
    state['layer0/laws'] = state['layer0/laws'][:-1]
    path = tmp_path / 'bad.npz'
    np.savez(path, format=np.array(checkpoint.FORMAT), version=np.array(checkpoint.VERSION),
             model=np.array('DSM'), **{'state/' + k: v for k, v in state.items()})
    with pytest.raises(CheckpointError, match='layer0/laws'):
        load_checkpoint(path)


def test_a_failed_write_leaves_the_old_checkpoint_and_no_temporary_file(tmp_path, linear_body,
                                                                        monkeypatch):
    model, _ = trained('AS', linear_body)
    path = tmp_path / 'as.npz'
    save_checkpoint(path, model)
    before = path.read_bytes()

    def broken(stream, **arrays):
        stream.write(b'half a file')
        raise OSError('disk full')

    monkeypatch.setattr(checkpoint.np, 'savez', broken)
    with pytest.raises(OSError, match='disk full'):
        save_checkpoint(path, model)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ['as.npz']
    assert zipfile.is_zipfile(path)


def katana_trained(variant=300):
    arm = KatanaArm(variant=variant)
    return trained('DSM', arm)[0], arm_record(variant)


def test_a_katana_checkpoint_records_its_arm_and_loads_on_the_same_arm(tmp_path):
    model, arm = katana_trained()
    path = tmp_path / 'dsm.npz'
    save_checkpoint(path, model, arm=arm)
    with np.load(path, allow_pickle=False) as data:
        assert str(data['arm/variant']) == '300'
        assert str(data['arm/joint_convention']) == JOINT_CONVENTION
    restored = load_checkpoint(path, expected_model='DSM', arm=arm_record(300))
    assert restored.n_neurons == model.n_neurons


def test_a_checkpoint_of_another_variant_or_convention_is_refused_saying_both(tmp_path):
    model, arm = katana_trained(400)
    path = tmp_path / 'dsm.npz'
    save_checkpoint(path, model, arm=arm)
    with pytest.raises(CheckpointError) as info:
        load_checkpoint(path, arm=arm_record(300))
    message = str(info.value)
    assert str(path) in message
    assert "learned on an arm of joint_convention 'katana_description', variant '400'" in message
    assert "this one is joint_convention 'katana_description', variant '300'" in message
    save_checkpoint(path, model, arm=dict(arm, joint_convention='other'))
    with pytest.raises(CheckpointError, match="joint_convention 'other'"):
        load_checkpoint(path, arm=arm)


def test_a_checkpoint_that_records_no_arm_is_refused_where_an_arm_is_expected(tmp_path):
    model, arm = katana_trained()
    path = tmp_path / 'dsm.npz'
    save_checkpoint(path, model)
    assert load_checkpoint(path).n_neurons == model.n_neurons  # no arm asked for: fine
    expected = f"{path}.*records no arm; this one is joint_convention 'katana_description'"
    with pytest.raises(CheckpointError, match=expected):
        load_checkpoint(path, arm=arm)


def test_a_checkpoint_from_before_the_arm_was_recorded_is_refused_saying_why(tmp_path):
    # What version 1 wrote: the header and the state, no arm; its wrist pitch had the
    # sign opposite to the published one.
    model, arm = katana_trained()
    path = tmp_path / 'old.npz'
    np.savez(path, format=np.array(checkpoint.FORMAT), version=np.array(1),
             model=np.array('DSM'), **{'state/' + k: v for k, v in model.state_dict().items()})
    for kwargs in ({}, {'arm': arm}):
        with pytest.raises(CheckpointError) as info:
            load_checkpoint(path, **kwargs)
        message = str(info.value)
        assert str(path) in message and 'format version 1' in message
        assert 'katana_motor4_lift_joint' in message and 'learn the model again' in message
