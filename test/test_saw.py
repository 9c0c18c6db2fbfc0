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

"""SAW categorisation: exact winners at every scale, activities, storage."""

from katana_sm.core.saw import lms_step, Rows, SAW, wta
import numpy as np
import pytest


def naive_winner(prototypes, e):
    d = np.abs(prototypes - e).sum(axis=1)
    return int(np.argmin(d)), 1.0 - d.min() / prototypes.shape[1]


def test_empty_layer_has_no_winner():
    saw = SAW(3)
    assert saw.winner(np.zeros(3)) == (-1, 0.0)
    k, a = saw.winners(np.zeros((2, 3)))
    assert k.tolist() == [-1, -1] and a.tolist() == [0.0, 0.0]


def test_activity_is_one_minus_mean_l1_distance():
    saw = SAW(2)
    saw.recruit([0.2, 0.4])
    k, a = saw.winner([0.3, 0.1])
    assert k == 0
    assert a == pytest.approx(1.0 - (0.1 + 0.3) / 2)


@pytest.mark.parametrize('n', [10, 1500, 6000])
def test_winner_equals_a_full_scan_while_neurons_are_recruited(n):
    rng = np.random.default_rng(n)
    saw = SAW(4)
    points = rng.random((n, 4))
    checks = set(np.linspace(1, n, 7, dtype=int).tolist())
    for i, p in enumerate(points, start=1):
        saw.recruit(p)
        if i in checks:
            for q in rng.random((20, 4)):
                k, a = saw.winner(q)
                k_ref, a_ref = naive_winner(points[:i], q)
                assert a == pytest.approx(a_ref, abs=1e-12)
                assert np.abs(points[k] - q).sum() == pytest.approx(
                    np.abs(points[k_ref] - q).sum(), abs=1e-12)


def test_batch_winners_equal_single_winners():
    rng = np.random.default_rng(1)
    saw = SAW(3)
    for p in rng.random((3000, 3)):
        saw.recruit(p)
    queries = rng.random((50, 3))
    ks, acts = saw.winners(queries)
    for q, k, a in zip(queries, ks, acts):
        k1, a1 = saw.winner(q)
        assert a == pytest.approx(a1, abs=1e-12)


def test_prototypes_view_is_read_only_and_storage_grows():
    saw = SAW(2, capacity=1)
    for i in range(100):
        saw.recruit([i, i])
    assert len(saw) == 100
    with pytest.raises(ValueError):
        saw.prototypes[0, 0] = 5.0
    assert saw.prototypes[99].tolist() == [99.0, 99.0]


def test_adapting_a_prototype_moves_it_and_keeps_winners_exact():
    rng = np.random.default_rng(2)
    saw = SAW(2)
    for p in rng.random((2000, 2)):
        saw.recruit(p)
    saw.winner([0.5, 0.5])  # builds the index
    saw.adapt(0, [0.5, 0.5], 1.0)
    assert saw.winner([0.5, 0.5])[1] == pytest.approx(1.0)


def test_wta_binarises_on_the_winner():
    assert wta([0.1, 0.7, 0.3]).tolist() == [0.0, 1.0, 0.0]
    assert wta([]).tolist() == []


def test_lms_step_moves_toward_target_by_rate():
    assert lms_step(np.array([0.0]), 1.0, 0.0, 0.25).tolist() == [0.25]


def test_rows_append_and_load():
    rows = Rows(2, capacity=1)
    for i in range(10):
        assert rows.append([i, -i]) == i
    assert rows.array.shape == (10, 2)
    rows.load(np.ones((3, 2)))
    assert len(rows) == 3


def test_saw_rejects_a_zero_dimension_input():
    with pytest.raises(ValueError, match='n_inputs'):
        SAW(0)
