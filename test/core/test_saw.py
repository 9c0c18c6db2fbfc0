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

from katana_sm.core.saw import (l1_distances, lms_step, nearest_k, Rows, SAW, winners_at,
                                wta)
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
    saw.adapt(0, [0.5, 0.5], 1.0)
    assert saw.winner([0.5, 0.5]) == (0, pytest.approx(1.0))
    # Many small moves, some across cells and far outside the grid's spread.
    for k in rng.integers(0, 2000, 300):
        saw.adapt(int(k), rng.random(2) * 3.0 - 1.0, float(rng.random()))
    protos = saw.prototypes.copy()
    for q in rng.random((100, 2)) * 3.0 - 1.0:
        assert saw.winner(q)[0] == naive_winner(protos, q)[0]


def _walk(rng, n, dims, step=0.01):
    return np.mod(np.cumsum(rng.integers(-1, 2, (n, dims)) * step, axis=0) + 0.5, 1.0)


@pytest.mark.parametrize('case', ['walk 4-D', 'walk 3-D', 'duplicates', '1-D', '6-D',
                                  'cluster and outliers', 'far queries'])
def test_grid_winner_is_the_oldest_nearest_as_in_a_full_scan(case):
    # The grid search is exact: the same neuron as argmin over all prototypes
    # (which returns the oldest of equally near ones), whatever the layout.
    rng = np.random.default_rng(7)
    points = {
        'walk 4-D': lambda: _walk(rng, 6000, 4) + rng.normal(0.0, 0.002, (6000, 4)),
        'walk 3-D': lambda: _walk(rng, 6000, 3),
        'duplicates': lambda: np.repeat(rng.random((2000, 4)), 3, axis=0),
        '1-D': lambda: rng.random((3000, 1)),
        '6-D': lambda: rng.random((4000, 6)),
        'cluster and outliers': lambda: np.concatenate(
            [rng.normal(0.5, 1e-4, (3000, 4)), rng.random((30, 4)) * 100.0]),
        'far queries': lambda: rng.random((3000, 4)),
    }[case]()
    dims = points.shape[1]
    saw = SAW(dims)
    for p in points:
        saw.recruit(p)
    assert saw._grid is not None
    queries = np.concatenate([
        points[rng.integers(0, len(points), 40)] + rng.normal(0.0, 0.01, (40, dims)),
        points[rng.integers(0, len(points), 10)],
        rng.random((20, dims)) * (30.0 if case == 'far queries' else 3.0) - 1.0])
    for q in queries:
        k, a = saw.winner(q)
        k_ref, a_ref = naive_winner(points, q)
        assert k == k_ref
        assert a == pytest.approx(a_ref, abs=1e-12)
    # A batch large enough to go through the grid rather than a full scan.
    batch = np.tile(queries, (12, 1))
    assert len(batch) * len(points) > 2_000_000
    ks, _ = saw.winners(batch)
    assert ks.tolist() == [naive_winner(points, q)[0] for q in queries] * 12


def test_the_grid_is_rebuilt_only_when_the_layer_doubles(monkeypatch):
    # Amortised O(1) recruitment: each regrid costs O(n) and comes after n/2
    # recruitments at least, so 10^5 recruitments trigger about log2(10^5/1024) of them.
    saw = SAW(4)
    sizes = []
    regrid = saw._regrid

    def counting():
        sizes.append(len(saw))
        regrid()

    monkeypatch.setattr(saw, '_regrid', counting)
    for p in _walk(np.random.default_rng(3), 100_000, 4):
        saw.recruit(p)
    assert sizes[0] == 1025
    assert all(b >= 2 * a for a, b in zip(sizes, sizes[1:]))
    assert len(sizes) == 7
    # Sized for the data: an occupied cell holds a few prototypes on average.
    assert 1.0 <= len(saw) / len(saw._grid.cells) <= 10.0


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


def test_winners_of_several_layers_at_once_equal_each_layers_winner():
    # Layers of every kind at once: empty, scanned, gridded (one with outliers far
    # outside its grid), sharing postures or not, as the layers of a DSM.
    rng = np.random.default_rng(11)
    walk = _walk(rng, 5000, 4)
    layers = [SAW(4) for _ in range(5)]
    for p in walk:
        layers[0].recruit(p)
        if rng.random() < 0.5:
            layers[1].recruit(p)
    for p in walk[:300]:
        layers[2].recruit(p)
    for p in np.concatenate([rng.random((3000, 4)), rng.random((5, 4)) * 50.0]):
        layers[3].recruit(p)
    queries = np.concatenate([walk[rng.integers(0, 5000, 60)] + rng.normal(0, 0.01, (60, 4)),
                              walk[rng.integers(0, 5000, 10)],
                              rng.random((30, 4)) * 4.0 - 1.5, [[1e6, 0.0, 0.0, 0.0]]])
    for q in queries:
        together = winners_at(layers, q)
        alone = [layer.winner(q) for layer in layers]
        assert [k for k, _ in together] == [k for k, _ in alone]
        assert [a for _, a in together] == pytest.approx([a for _, a in alone], abs=1e-12)
        for layer, (k, _) in zip(layers, together):
            if len(layer):
                assert k == naive_winner(layer.prototypes, q)[0]
            else:
                assert k == -1


def scan_k(prototypes, e, k):
    d = np.abs(prototypes - e).sum(axis=1)
    order = np.lexsort((np.arange(len(d)), d))[:k]
    return order, d[order]


@pytest.mark.parametrize('n, dims', [(300, 4), (3000, 4), (3000, 3), (2500, 6)])
def test_k_nearest_equal_a_full_scan_near_far_and_on_duplicates(n, dims):
    rng = np.random.default_rng(n + dims)
    saw = SAW(dims)
    walk = np.cumsum(rng.normal(0.0, 0.004, (n, dims)), axis=0) % 1.0
    for p in np.vstack([walk, walk[:40]]):  # duplicated prototypes tie exactly
        saw.recruit(p)
    near = walk[rng.integers(0, n, 60)] + rng.normal(0.0, 0.01, (60, dims))
    queries = np.vstack([near, walk[:10], rng.random((20, dims)), rng.random((10, dims)) * 3 - 1])
    for k in (1, 5, 24):
        for q in queries:
            index, distance = nearest_k(saw, q, k)
            ref_index, ref_distance = scan_k(saw.prototypes, q, k)
            assert index.tolist() == ref_index.tolist()
            np.testing.assert_allclose(distance, ref_distance, rtol=0, atol=1e-12)


def test_k_nearest_of_a_small_or_empty_layer_is_all_of_it():
    saw = SAW(2)
    assert nearest_k(saw, [0.1, 0.1], 3)[0].tolist() == []
    for p in ([0.0, 0.0], [1.0, 1.0]):
        saw.recruit(p)
    index, distance = nearest_k(saw, [0.9, 0.9], 5)
    assert index.tolist() == [1, 0] and distance == pytest.approx([0.2, 1.8])


@pytest.mark.parametrize('dims', [1, 3, 4, 7, 8, 11])
def test_l1_distances_equal_numpys_row_sums_to_the_last_bit(dims):
    # The fast path adds columns left to right; it must give numpy's sums exactly.
    rng = np.random.default_rng(dims)
    for rows in (1, 5, 255, 256, 257, 1000, 2311, 5000):
        w = rng.uniform(-1.0, 1.0, (rows, dims)) * 10.0 ** rng.uniform(-6, 6, (rows, dims))
        e = rng.uniform(-1.0, 1.0, dims)
        assert np.array_equal(l1_distances(w, e), np.abs(w - e).sum(axis=1))
    # Broadcast shapes, as the batch policies use them.
    p = rng.uniform(size=(700, dims))
    q = rng.uniform(size=(6, dims))
    assert np.array_equal(l1_distances(p[None], q[:, None]),
                          np.abs(p[None] - q[:, None]).sum(axis=2))
    c = rng.uniform(size=(9, 4, 48, dims))
    t = rng.uniform(size=(9, dims))
    assert np.array_equal(l1_distances(c, t[:, None, None]),
                          np.abs(c - t[:, None, None]).sum(axis=3))
