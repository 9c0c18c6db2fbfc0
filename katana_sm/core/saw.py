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
Selective adaptive winner (SAW) categorisation with a fast winner search.

The activity of prototype ``k`` for an input ``e`` of ``N`` dimensions is
``A_k = 1 - (1/N) * sum_j |w_kj - e_j|`` (paper eq. 10), so the winner of the
winner-takes-all (WTA) layer is the prototype nearest to ``e`` in L1 distance.

Recruitment stores a prototype in a growing array (capacity doubling: amortised
O(1) per neuron, memory O(neurons)). The winner search combines a k-d tree over
the older prototypes with an exact scan of the recently recruited ones; the tree
is rebuilt when the unindexed tail grows past a fraction of the indexed part, so
its cost per recruited neuron stays a small constant times ``log N``.
"""

import numpy as np
from scipy.spatial import cKDTree

# Below this many prototypes a plain scan is faster than any index.
_SCAN_LIMIT = 1024


class SAW:
    """
    A layer of recruited prototypes over an input space of ``n_inputs`` dimensions.

    Inputs are expected in normalised units ([0, 1] per dimension), so activities
    lie in [0, 1] for inputs inside the box.

    :param n_inputs: dimension ``N`` of the input vector ``e``.
    :param capacity: initial storage, grown by doubling as neurons are recruited.
    """

    def __init__(self, n_inputs, capacity=64):
        if int(n_inputs) < 1:
            raise ValueError(f'n_inputs must be >= 1, got {n_inputs}')
        self.n_inputs = int(n_inputs)
        self._w = np.empty((max(int(capacity), 1), self.n_inputs))
        self._n = 0
        self._tree = None
        self._n_indexed = 0

    # -- storage ---------------------------------------------------------------

    def __len__(self):
        return self._n

    @property
    def prototypes(self):
        """Recruited prototypes, shape ``(n_neurons, n_inputs)`` (a read-only view)."""
        view = self._w[:self._n]
        view.flags.writeable = False
        return view

    def recruit(self, e):
        """
        Recruit a neuron whose prototype is ``e`` (one-shot learning).

        :param e: input, shape ``(n_inputs,)``.
        :return: index of the new neuron.
        """
        e = np.asarray(e, dtype=float).reshape(self.n_inputs)
        if self._n == len(self._w):
            grown = np.empty((2 * len(self._w), self.n_inputs))
            grown[:self._n] = self._w[:self._n]
            self._w = grown
        self._w[self._n] = e
        self._n += 1
        return self._n - 1

    def adapt(self, k, e, rate):
        """Move prototype ``k`` toward ``e`` by ``rate`` (paper eq. 11)."""
        if rate == 0.0:
            return
        self._w[k] += rate * (np.asarray(e, dtype=float) - self._w[k])
        # A moved prototype invalidates the index that holds it.
        if k < self._n_indexed:
            self._tree = None
            self._n_indexed = 0

    def load(self, prototypes):
        """Replace all prototypes (used when restoring a checkpoint)."""
        prototypes = np.asarray(prototypes, dtype=float).reshape(-1, self.n_inputs)
        self._w = np.empty((max(64, len(prototypes)), self.n_inputs))
        self._w[:len(prototypes)] = prototypes
        self._n = len(prototypes)
        self._tree = None
        self._n_indexed = 0

    # -- winner search ---------------------------------------------------------

    def _refresh_index(self):
        tail = self._n - self._n_indexed
        if self._n <= _SCAN_LIMIT:
            return
        if self._tree is None or tail > max(_SCAN_LIMIT, self._n_indexed // 32):
            self._tree = cKDTree(self._w[:self._n].copy())
            self._n_indexed = self._n

    def winner(self, e):
        """
        Return the WTA winner for one input.

        :param e: input, shape ``(n_inputs,)``.
        :return: ``(k, activity)``; ``(-1, 0.0)`` when no neuron is recruited.
        """
        if self._n == 0:
            return -1, 0.0
        e = np.asarray(e, dtype=float).reshape(self.n_inputs)
        self._refresh_index()
        if self._tree is None:
            d = np.abs(self._w[:self._n] - e).sum(axis=1)
            k = int(np.argmin(d))
            best = d[k]
        else:
            best, k = self._tree.query(e, p=1)
            k = int(k)
            if self._n > self._n_indexed:
                d = np.abs(self._w[self._n_indexed:self._n] - e).sum(axis=1)
                j = int(np.argmin(d))
                if d[j] < best:
                    best, k = d[j], self._n_indexed + j
        return k, 1.0 - float(best) / self.n_inputs

    def winners(self, inputs):
        """
        Return the WTA winners for a batch of inputs.

        :param inputs: shape ``(n_samples, n_inputs)``.
        :return: ``(k, activity)`` arrays of shape ``(n_samples,)``; ``k`` is -1 and the
            activity 0 when no neuron is recruited.
        """
        inputs = np.asarray(inputs, dtype=float).reshape(-1, self.n_inputs)
        n_samples = len(inputs)
        if self._n == 0:
            return np.full(n_samples, -1), np.zeros(n_samples)
        self._refresh_index()
        if self._tree is None:
            best = np.full(n_samples, np.inf)
            k = np.zeros(n_samples, dtype=int)
            start = 0
        else:
            best, k = self._tree.query(inputs, p=1)
            k = np.asarray(k, dtype=int)
            start = self._n_indexed
        # Scan the unindexed prototypes in blocks to bound temporary memory.
        block = max(1, 2 ** 22 // max(1, n_samples * self.n_inputs))
        for lo in range(start, self._n, block):
            hi = min(self._n, lo + block)
            d = np.abs(self._w[lo:hi][None, :, :] - inputs[:, None, :]).sum(axis=2)
            j = np.argmin(d, axis=1)
            dj = d[np.arange(n_samples), j]
            better = dj < best
            best = np.where(better, dj, best)
            k = np.where(better, lo + j, k)
        return k, 1.0 - best / self.n_inputs


def wta(activities):
    """
    Binarise a vector of activities: 1 for the winner, 0 elsewhere (paper's WTA).

    :param activities: shape ``(n_neurons,)``.
    :return: float array of the same shape with a single 1 (all zeros if empty).
    """
    activities = np.asarray(activities, dtype=float)
    out = np.zeros_like(activities)
    if activities.size:
        out[int(np.argmax(activities))] = 1.0
    return out


def lms_step(weight, target, output, rate, gain=1.0):
    """
    Return the LMS update of one winner's weight (paper eq. 14 and 19).

    ``dW = rate * (target - output) * gain``, where ``gain`` is the winner's input
    (1 for the binarised WTA output, the motor command for the SLE).
    """
    return weight + rate * (np.asarray(target) - np.asarray(output)) * gain


class Rows:
    """
    A growable 2-D array of rows (capacity doubling: amortised O(1) append).

    :param n_cols: row width.
    :param capacity: initial number of rows held without reallocating.
    """

    def __init__(self, n_cols, capacity=64):
        self._a = np.zeros((max(int(capacity), 1), int(n_cols)))
        self._n = 0

    def __len__(self):
        return self._n

    def append(self, row):
        """Append one row; return its index."""
        if self._n == len(self._a):
            grown = np.zeros((2 * len(self._a), self._a.shape[1]))
            grown[:self._n] = self._a[:self._n]
            self._a = grown
        self._a[self._n] = row
        self._n += 1
        return self._n - 1

    @property
    def array(self):
        """The rows, shape ``(len(self), n_cols)`` (a writable view)."""
        return self._a[:self._n]

    def load(self, rows):
        """Replace all rows."""
        rows = np.asarray(rows, dtype=float).reshape(-1, self._a.shape[1])
        self._a = np.zeros((max(64, len(rows)), self._a.shape[1]))
        self._a[:len(rows)] = rows
        self._n = len(rows)
