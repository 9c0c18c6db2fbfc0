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

"""A controller saves its model on a schedule and at shutdown, and starts again from it."""

import os
import re

from katana_sm.core import checkpoint as checkpoints
from katana_sm.core.checkpoint import load_checkpoint, save_checkpoint
from katana_sm.core.katana import arm_record, katana_space
from katana_sm.core.models import build_model
from nodes_support import diagnostics
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(150)


def dsm_metrics(messages):
    return [diagnostics(m)['DSM'] for _, m in messages]


def test_a_dsm_controller_restarted_from_its_checkpoint_has_its_neurons_back(
        start_node, probe, tmp_path):
    checkpoint = tmp_path / 'dsm.npz'
    controller = {'mode': 'realtime', 'checkpoint': str(checkpoint),
                  'checkpoint_period_s': 1.0, 'metrics_period_s': 0.2}
    start_node('katana_sm.nodes.arm_sim', namespace='/arm', parameters={'mode': 'realtime'})
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters=controller, remaps=(('babble_commands', '/babble_commands'),))
    babbling = start_node('katana_sm.nodes.babbling',
                          parameters={'mode': 'realtime', 'rate_hz': 100.0, 'arms': ['/arm']})
    metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    phase = probe.publisher('std_msgs/msg/String', '/experiment/phase')
    probe.publish_matched(phase, probe.message('std_msgs/msg/String', data='babble'), count=3)

    # A few hundred babbling steps, and the periodic save happens while it runs.
    assert probe.spin_until(
        lambda: metrics and int(dsm_metrics(metrics)[-1]['babble_steps']) >= 300, 60.0), \
        ctrl.log()
    assert probe.spin_until(checkpoint.exists, 10.0)
    assert ctrl.alive()

    # Babbling stops, so learning does; the count the controller reports is then final.
    babbling.stop()
    since = len(metrics)
    assert probe.spin_until(lambda: len(metrics) >= since + 3, 10.0)
    last = dsm_metrics(metrics)[-3:]
    assert len({m['babble_steps'] for m in last}) == 1, last
    neurons = int(last[-1]['neurons'])
    assert neurons > 0

    os.unlink(checkpoint)  # what is there now comes from the save at shutdown
    assert ctrl.stop() == 0, ctrl.log()
    assert checkpoint.exists()
    assert load_checkpoint(checkpoint, expected_model='DSM',
                           arm=arm_record(300)).n_neurons == neurons

    # Take what the stopped controller sent last, so that a report counted below is the
    # new one's (a fresh-clone run counted the old one's, and read the new log too soon).
    probe.spin_for(0.5)
    since = len(metrics)
    again = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                       parameters=controller)
    assert again.wait_log(
        rf'DSM restored from {re.escape(str(checkpoint))} \({neurons} neurons\)', 30.0), \
        again.log()
    assert probe.spin_until(lambda: len(metrics) > since, 30.0), again.log()
    assert int(dsm_metrics(metrics)[-1]['neurons']) == neurons


@pytest.mark.parametrize('content, reason', [
    (b'not a checkpoint at all', 'not a readable .npz file'),
    ('AS', "holds model 'AS', expected 'DSM'"),
], ids=['corrupt', 'other_model'])
def test_a_dsm_controller_given_a_bad_checkpoint_exits_at_start_naming_the_file(
        start_node, tmp_path, content, reason):
    checkpoint = tmp_path / 'bad.npz'
    if isinstance(content, bytes):
        checkpoint.write_bytes(content)
    else:
        save_checkpoint(checkpoint, build_model(content, katana_space()))
    before = checkpoint.read_bytes()
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint)})
    assert ctrl.wait(timeout_s=60.0) != 0
    log = ctrl.log()
    assert str(checkpoint) in log and reason in log, log
    # The refused file is left as it was (no save at shutdown over it).
    assert checkpoint.read_bytes() == before


def saved_dsm(path, step=0.01, variant=300, **config):
    from katana_sm.core.dsm import DSMConfig

    model = build_model('DSM', katana_space(step, variant=variant),
                        DSMConfig(**dict({'vigilance': 0.003}, **config)))
    save_checkpoint(path, model, arm=arm_record(variant))
    return path.read_bytes()


@pytest.mark.parametrize('overrides', [False, True])
def test_a_checkpoint_of_another_katana_is_refused_naming_both_whatever_the_overrides(
        start_node, tmp_path, overrides):
    checkpoint = tmp_path / 'dsm.npz'
    before = saved_dsm(checkpoint, variant=400)
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint),
                                  'checkpoint_overrides': overrides})
    assert ctrl.wait(timeout_s=60.0) == 1, ctrl.log()
    log = ctrl.log()
    assert str(checkpoint) in log and "variant '400'; this one is" in log, log
    assert "variant '300'" in log and 'Traceback' not in log, log
    assert checkpoint.read_bytes() == before


def test_a_checkpoint_from_before_the_arm_was_recorded_is_refused_saying_why(
        start_node, tmp_path):
    # What a controller saved before checkpoints recorded the arm (format version 1),
    # when the wrist pitch turned the other way from the real arm's.
    checkpoint = tmp_path / 'dsm.npz'
    model = build_model('DSM', katana_space())
    np.savez(checkpoint, format=np.array(checkpoints.FORMAT), version=np.array(1),
             model=np.array('DSM'), **{'state/' + k: v for k, v in model.state_dict().items()})
    before = checkpoint.read_bytes()
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint)})
    assert ctrl.wait(timeout_s=60.0) == 1, ctrl.log()
    log = ctrl.log()
    assert str(checkpoint) in log and 'format version 1' in log, log
    assert 'katana_motor4_lift_joint' in log and 'learn the model again' in log, log
    assert checkpoint.read_bytes() == before


def test_a_400_controller_restores_its_own_checkpoint(start_node, probe, tmp_path):
    checkpoint = tmp_path / 'dsm.npz'
    saved_dsm(checkpoint, variant=400)
    metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint), 'arm.variant': 400,
                                  'metrics_period_s': 0.2})
    assert probe.spin_until(lambda: metrics, 30.0), ctrl.log()
    assert f'DSM restored from {checkpoint}' in ctrl.log(), ctrl.log()
    assert ctrl.alive()


def test_the_latency_benchmarks_controller_starts_from_the_checkpoint_it_writes(
        start_node, probe, tmp_path):
    # `make bench` failed when checkpoints began to record their arm: the benchmark
    # saved one that recorded none, and its controller refused it at start.
    from benchmarks import bench_latency
    checkpoint = str(tmp_path / 'dsm.npz')
    model, _ = bench_latency.build_model(neurons_per_layer=50)
    bench_latency.write_checkpoint(checkpoint, model)
    spec = bench_latency._controller(checkpoint)
    metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', spec.namespace + '/metrics')
    ctrl = start_node(spec.module, namespace=spec.namespace,
                      parameters=dict(spec.parameters, metrics_period_s=0.2))
    assert ctrl.wait_log(re.escape(f'DSM restored from {checkpoint}'), 30.0), ctrl.log()
    assert probe.spin_until(lambda: metrics, 30.0), ctrl.log()
    assert dsm_metrics(metrics)[-1]['neurons'] == str(4 * 50)
    assert ctrl.alive()


def test_a_checkpoint_whose_model_configuration_differs_is_refused_naming_every_key(
        start_node, tmp_path):
    checkpoint = tmp_path / 'dsm.npz'
    before = saved_dsm(checkpoint, vigilance=0.05, lms_rate=0.2)
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint)})
    assert ctrl.wait(timeout_s=60.0) == 1, ctrl.log()
    log = ctrl.log()
    assert str(checkpoint) in log and 'differs from the declared one' in log, log
    assert 'dsm.vigilance: declared 0.003, checkpoint 0.05' in log, log
    assert 'dsm.lms_rate: declared 0.1, checkpoint 0.2' in log, log
    assert 'checkpoint_overrides' in log and 'Traceback' not in log, log
    assert checkpoint.read_bytes() == before


def test_a_checkpoint_of_another_step_is_refused_naming_it(start_node, tmp_path):
    checkpoint = tmp_path / 'dsm.npz'
    before = saved_dsm(checkpoint, step=0.02)
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint)})
    assert ctrl.wait(timeout_s=60.0) == 1, ctrl.log()
    assert 'step: declared 0.01, checkpoint 0.02' in ctrl.log(), ctrl.log()
    assert checkpoint.read_bytes() == before


def test_checkpoint_overrides_keeps_the_checkpoints_configuration_with_a_warning(
        start_node, probe, tmp_path):
    checkpoint = tmp_path / 'dsm.npz'
    saved_dsm(checkpoint, vigilance=0.05)
    metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint), 'checkpoint_overrides': True,
                                  'metrics_period_s': 0.2})
    assert probe.spin_until(lambda: metrics, 30.0), ctrl.log()
    log = ctrl.log()
    assert re.search(r'WARN.*checkpoint_overrides: keeping the checkpoint.s configuration '
                     r'.*dsm.vigilance: declared 0.003, checkpoint 0.05', log), log
    # What was loaded, and from where, is said.
    assert re.search(rf'DSM restored from {re.escape(str(checkpoint))} \(0 neurons\), '
                     r"dsm.\* = \{.*'vigilance': 0.05", log), log
    assert ctrl.alive()


def test_a_controller_that_fails_to_start_writes_no_checkpoint(start_node, tmp_path):
    # A fresh checkpoint saved here would be loaded by the corrected restart instead of
    # its parameters.
    checkpoint = tmp_path / 'dsm.npz'
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint), 'dsm.vigilence': 0.05})
    assert ctrl.wait(timeout_s=60.0) == 1, ctrl.log()
    assert "parameter 'dsm.vigilence'" in ctrl.log()
    assert not checkpoint.exists()
    assert os.listdir(tmp_path) == [p for p in os.listdir(tmp_path) if p.endswith('.log')]


def test_a_fresh_controller_says_it_starts_a_new_model_and_where_it_will_save(
        start_node, probe, tmp_path):
    checkpoint = tmp_path / 'new' / 'dsm.npz'
    metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'checkpoint': str(checkpoint), 'dsm.vigilance': 0.01,
                                  'metrics_period_s': 0.2})
    assert probe.spin_until(lambda: metrics, 30.0), ctrl.log()
    assert re.search(r"DSM: a fresh model, dsm.\* = \{'vigilance': 0.01.*step 0.01 rad; it "
                     rf'will be saved to {re.escape(str(checkpoint))}', ctrl.log()), ctrl.log()
