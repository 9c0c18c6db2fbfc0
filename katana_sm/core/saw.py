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

Recruitment stores a prototype in a growing array (capacity doubling) and files
it in one cell of a uniform grid, a hash of cells over the first ``G = min(N, 4)``
input dimensions: amortised O(1) per neuron, memory O(neurons). The grid's cell
width is chosen again, in O(n), each time the layer doubles, so that an occupied
cell holds a few prototypes whatever the layer's size and spread. The winner
search is exact: it visits cells in shells of growing L1 distance from the input,
skips any cell whose box is farther than the best prototype found so far (the
L1 distance over ``G`` dimensions bounds the full one from below), and stops
when no unvisited cell can hold a nearer one. Ties go to the oldest prototype,
as in a plain scan.
"""

import itertools
import math

import numpy as np

# Below this many prototypes a plain scan is faster than any index.
_SCAN_LIMIT = 1024
# The grid covers at most this many input dimensions (cells to visit grow as 3^G).
_GRID_DIMS = 4
# Shells 0.._SHELLS of cells are visited by offset; beyond, the search descends a pyramid.
_SHELLS = 2
# Each level of the pyramid above the cells groups this many per dimension.
_FANOUT = 4
# The pyramid grows levels until its top has at most this many cells.
_TOP = 16
# Cells evaluated at a time, nearest first, by the search for far inputs.
_CHUNK = 16
# Prototypes an occupied cell should hold on average.
_OCCUPANCY = 3.0
# A batch of inputs is scanned in full below this many (input, prototype) pairs.
_BATCH_SCAN = 2_000_000
# From this many coordinates on, l1_distances adds columns instead of reducing rows.
_COLUMNS_FROM = 1024


def _group(keys):
    """Return ``{key: [positions of key in keys]}``, keys in order of first appearance."""
    groups = {}
    for i, key in enumerate(keys):
        members = groups.get(key)
        if members is None:
            groups[key] = [i]
        else:
            members.append(i)
    return groups


def _shell_tables(g):
    """
    Return the cell offsets of shells ``0.._SHELLS`` around a cell, for ``g`` dimensions.

    Shell ``s`` holds the offsets ``o`` with ``sum_j max(0, |o_j| - 1) == s``: any
    point of such a cell is at least ``s`` cell widths (L1) from any point of the
    centre cell. For an input at fraction ``f`` (in ``[0, 1)^g``) of its cell, the
    L1 distance to the box of the cell at ``o``, in cell widths, is
    ``base + slope @ f`` with ``base_j = o_j`` if ``o_j > 0``, ``-o_j - 1`` if
    ``o_j < 0``, else 0, and ``slope_j = -1, +1, 0`` likewise.

    :return: list over shells of ``(offsets (m, g) int64, base (m,), slope (m, g))``.
    """
    r = _SHELLS + 1
    grid = np.array(list(itertools.product(range(-r, r + 1), repeat=g)), dtype=np.int64)
    shell = np.maximum(np.abs(grid) - 1, 0).sum(axis=1)
    tables = []
    for s in range(_SHELLS + 1):
        o = grid[shell == s]
        base = np.where(o > 0, o, np.where(o < 0, -o - 1, 0)).sum(axis=1).astype(float)
        slope = np.where(o > 0, -1.0, np.where(o < 0, 1.0, 0.0))
        tables.append((o, base, slope))
    return tables


def l1_distances(w, e):
    """
    Return ``np.abs(w - e).sum(axis=-1)``: the L1 distance of each row of ``w`` to ``e``.

    The same values to the last bit, faster for many rows: numpy adds the terms of a
    row of fewer than 8 left to right (pairwise summation starts at 8), and so does
    this, column by column, in a few vectorised passes instead of one reduction whose
    inner loop is 4 terms long (the tests check that the two agree).

    :param w: points, ``(..., n)``.
    :param e: point(s), broadcastable against ``w``.
    """
    n = w.shape[-1]
    if not 0 < n < 8 or w.size < _COLUMNS_FROM:
        return np.abs(w - e).sum(axis=-1)
    d = np.abs(w[..., 0] - e[..., 0])
    for j in range(1, n):
        d += np.abs(w[..., j] - e[..., j])
    return d


def k_smallest(index, distance, k):
    """Return the ``k`` smallest of ``distance`` with their ``index``, ties to the lower index."""
    if len(distance) > 4 * k:
        # Only those up to the k-th smallest distance (ties included) need ordering.
        keep = distance <= np.partition(distance, k - 1)[k - 1]
        index, distance = index[keep], distance[keep]
    order = np.lexsort((index, distance))[:k]
    return index[order], distance[order]


class _Grid:
    """
    The hash of cells behind a :class:`SAW` (see the module's docstring).

    Cell coordinates, relative to the cell of ``origin``, are packed into one int
    key, ``bits`` per dimension. A prototype whose cell does not fit (far outside
    the spread the grid was sized for) is kept in a short list that every search
    scans, until the next regrid. Single inputs are handled in plain Python, which
    beats numpy for a handful of coordinates.
    """

    def __init__(self, n_inputs):
        self.g = min(n_inputs, _GRID_DIMS)
        self.bits = min(21, 63 // self.g)
        self.shifts = [self.bits * j for j in range(self.g)]
        self.strides = np.int64(1) << np.array(self.shifts, dtype=np.int64)
        self.offset = 1 << (self.bits - 1)
        # Coordinates allowed in a key, with room for the shells' offsets either side.
        self.limit = self.offset - _SHELLS - 2
        self.tables = [((o @ self.strides), base, slope)
                       for o, base, slope in _shell_tables(self.g)]
        # The cells around a cell (the centre shell but for the cell itself), as a list.
        centre = self.tables[0][0]
        self.centre_row = int(np.flatnonzero(centre == 0)[0])
        self.ring = [int(o) for o in centre if o != 0]
        self.h = None

    def build(self, w, h_hint=None):
        """Size the grid for the prototypes ``w`` and file them all: O(n)."""
        x = w[:, :self.g]
        n = len(x)
        lo, hi = x.min(axis=0), x.max(axis=0)
        extent = float(np.max(hi - lo))
        # The smallest width whose cells all fit in a key.
        h_min = max(extent / self.limit, 1e-12)
        if h_hint is None:
            # As if the prototypes filled their bounding box evenly.
            volume = float(np.prod(np.maximum(hi - lo, extent / n + 1e-12)))
            h_hint = (volume * _OCCUPANCY / n) ** (1.0 / self.g)
        h = max(h_hint, h_min)
        self.origin = lo
        self.origin_list = lo.tolist()
        for _ in range(8):
            self.h = h
            keys = self._keys(x)
            ratio = _OCCUPANCY / (n / len(set(keys.tolist())))
            if 0.67 < ratio < 1.5 or (ratio > 1.0 and h <= h_min):
                break
            h = max(h * float(np.clip(ratio, 0.25, 4.0)) ** (1.0 / self.g), h_min)
        cells = _group(keys.tolist())
        self.far = cells.pop(-1, [])
        self.cells = cells
        self.cell_keys = list(cells)
        self.cell_q = self._coordinates(self.cell_keys)
        self._build_pyramid()

    def _build_pyramid(self):
        """
        Group the cells into coarser and coarser cells, up to a top of a few.

        Level ``l`` (``l >= 1``) maps the key of a cell ``_FANOUT**l`` cells wide to
        the rows (at level ``l - 1``) of the cells inside it; ``level_keys[l]`` and
        ``level_q[l]`` hold each row's key and coordinates. Level 0 is the cells.
        """
        self.levels = [self.cells]
        self.level_keys = [self.cell_keys]
        self.level_q = [self.cell_q]
        q = self.cell_q.array
        while len(self.level_keys[-1]) > _TOP and len(self.levels) < 12:
            groups = _group(self._pack(np.floor(q / _FANOUT)).tolist())
            self.levels.append(groups)
            self.level_keys.append(list(groups))
            self.level_q.append(self._coordinates(self.level_keys[-1]))
            q = self.level_q[-1].array

    def _keys(self, x):
        """Return the cell key of each row of ``x`` (``(n, g)``), -1 where it does not fit."""
        q = np.floor((x - self.origin) / self.h)
        fits = np.all(np.abs(q) <= self.limit, axis=1)
        return np.where(fits, self._pack(np.where(fits[:, None], q, 0)), -1)

    def _pack(self, q):
        """Return the keys of cells at integer coordinates ``q`` (``(n, g)``, floats)."""
        return (q.astype(np.int64) + self.offset) @ self.strides

    def _pack_one(self, q):
        """Return the key of one cell at integer coordinates ``q`` (a list of ints)."""
        return sum((c + self.offset) << s for c, s in zip(q, self.shifts))

    def _coordinates(self, keys):
        """Return the cells' integer coordinates (floats) from their keys, as :class:`Rows`."""
        keys = np.array(keys, dtype=np.int64)
        mask = (1 << self.bits) - 1
        rows = Rows(self.g, capacity=max(64, 2 * len(keys)))
        rows.load(np.stack([((keys >> s) & mask) - self.offset for s in self.shifts],
                           axis=-1).astype(float).reshape(-1, self.g))
        return rows

    def _cell(self, e):
        """Return ``(q, key)`` of one input (a list of its first ``g`` coordinates)."""
        h = self.h
        q = [math.floor((x - o) / h) for x, o in zip(e, self.origin_list)]
        if max(q) > self.limit or min(q) < -self.limit:
            return q, -1
        return q, self._pack_one(q)

    def _file(self, k, key, q):
        if key < 0:
            self.far.append(k)
            return
        members = self.cells.get(key)
        if members is None:
            self.cells[key] = [k]
            self._new_row(0, key, q)
        else:
            members.append(k)

    def _new_row(self, level, key, q):
        """Append a cell at ``level`` and file it in its parents, creating them as needed."""
        row = len(self.level_keys[level])
        self.level_keys[level].append(key)
        self.level_q[level].append(q)
        for up in range(level + 1, len(self.levels)):
            q = [c // _FANOUT for c in q]
            key = self._pack_one(q)
            members = self.levels[up].get(key)
            if members is not None:
                members.append(row)
                return
            self.levels[up][key] = [row]
            row = len(self.level_keys[up])
            self.level_keys[up].append(key)
            self.level_q[up].append(q)

    def add(self, k, e):
        """File the new prototype ``k`` at ``e`` (a 1-D array): O(1)."""
        q, key = self._cell(e[:self.g].tolist())
        self._file(k, key, q)

    def move(self, k, old, new):
        """Re-file prototype ``k``, which moved from ``old`` to ``new`` (1-D arrays)."""
        _, was = self._cell(old[:self.g].tolist())
        q, key = self._cell(new[:self.g].tolist())
        if key == was:
            return
        if was < 0:
            self.far.remove(k)
        else:
            self.cells[was].remove(k)
        self._file(k, key, q)

    def nearest(self, w, e):
        """Return ``(k, distance)`` of the prototype of ``w`` nearest to ``e`` (L1)."""
        start = self.start(e)
        best, k = np.inf, -1
        if start is None:
            if self.far:
                best, k = self._closest(w, e, list(self.far), best, k)
            return self._descend(w, e, (e[:self.g] - self.origin) / self.h, best, k)
        if start[3]:
            best, k = self._closest(w, e, start[3], best, k)
        return self.finish(w, e, start, best, k)

    def start(self, e):
        """
        Begin a search: the candidates of the input's own cell (and the far list).

        :return: ``(z, q, base, candidates)``, or None for an input whose cell does not
            fit in a key (to search with :meth:`nearest`).
        """
        x = e[:self.g].tolist()
        q, base = self._cell(x)
        if base < 0:
            return None
        h = self.h
        z = [(v - o) / h for v, o in zip(x, self.origin_list)]
        cand = self.cells.get(base, [])
        return z, q, base, cand + self.far if self.far else list(cand)

    def finish(self, w, e, start, best, k):
        """End a search begun by :meth:`start`, ``(best, k)`` its own cell's result."""
        z, q, base, _ = start
        h = self.h
        get = self.cells.get
        if best == np.inf:
            # An empty cell: all of its neighbours, then the pyramid if they are empty too.
            keys = [base + o for o in self.ring]
            cand = list(itertools.chain.from_iterable(filter(None, map(get, keys))))
            if not cand:
                return self._descend(w, e, np.array(z), best, k)
            best, k = self._closest(w, e, cand, best, k)
            first = 1
        else:
            first = 0
        f = np.array(z) - q
        for s in range(first, _SHELLS + 1):
            if s * h > best:
                return k, best
            key_off, lb_base, lb_slope = self.tables[s]
            lb = (lb_base + lb_slope @ f) * h
            near = lb <= best
            if s == 0:
                near[self.centre_row] = False  # the own cell, done
            keys = (key_off[near] + base).tolist()
            cand = list(itertools.chain.from_iterable(filter(None, map(get, keys))))
            if cand:
                best, k = self._closest(w, e, cand, best, k)
        if (_SHELLS + 1) * h > best:
            return k, best
        return self._descend(w, e, np.array(z), best, k)

    def nearest_k(self, w, e, k):
        """
        Return the ``k`` prototypes nearest to ``e`` (L1) found within the shells.

        :return: ``(indices, distances)`` sorted by distance then index, or None when
            the shells cannot prove them the nearest (an input far from the
            prototypes: the caller scans them all).
        """
        start = self.start(e)
        if start is None:
            return None
        z, q, base, cand = start
        h = self.h
        get = self.cells.get
        f = np.array(z) - q
        found = list(cand)
        kth = np.inf
        for s in range(_SHELLS + 1):
            if s * h > kth:
                break
            key_off, lb_base, lb_slope = self.tables[s]
            near = (lb_base + lb_slope @ f) * h <= kth
            if s == 0:
                near[self.centre_row] = False  # the own cell, taken above
            keys = (key_off[near] + base).tolist()
            found.extend(itertools.chain.from_iterable(filter(None, map(get, keys))))
            if len(found) >= k:
                d = np.abs(w[found] - e).sum(axis=1)
                kth = float(np.partition(d, k - 1)[k - 1])
        else:
            if kth == np.inf or (_SHELLS + 1) * h <= kth:
                return None
        return k_smallest(np.array(found, dtype=np.int64), np.abs(w[found] - e).sum(axis=1), k)

    @staticmethod
    def _closest(w, e, cand, best, k):
        """Fold the candidates ``cand`` (indices) into ``(best, k)``, ties to the oldest."""
        # Sorted, argmin's first of equal distances is the oldest neuron.
        cand.sort()
        d = np.abs(w[cand] - e).sum(axis=1)
        j = int(d.argmin())
        m = float(d[j])
        if m > best:
            return best, k
        return m, cand[j] if m < best else min(k, cand[j])

    def _descend(self, w, e, z, best, k):
        """
        Search an input far from every prototype (none within the shells) exactly.

        From the pyramid's top down, a level keeps the cells whose box may hold a
        prototype nearer than the best found; a first greedy descent to the nearest
        box at each level finds a prototype that sets that bound.
        """
        top = len(self.levels) - 1
        rows = np.arange(len(self.level_keys[top]))
        if best == np.inf:
            row = int(rows[int(np.argmin(self._lower_bounds(top, rows, z)))])
            for level in range(top, 0, -1):
                children = np.array(self.levels[level][self.level_keys[level][row]])
                lb = self._lower_bounds(level - 1, children, z)
                row = int(children[int(np.argmin(lb))])
            first = self.cells[self.cell_keys[row]]
            if first:
                best, k = self._closest(w, e, first, best, k)
        for level in range(top, 0, -1):
            rows = rows[self._lower_bounds(level, rows, z) <= best]
            groups, keys = self.levels[level], self.level_keys[level]
            rows = np.array(list(itertools.chain.from_iterable(
                groups[keys[r]] for r in rows.tolist())), dtype=np.int64)
        return self._best_first(w, e, z, rows, best, k)

    def _lower_bounds(self, level, rows, z):
        """L1 distance from ``z`` (in cell widths) to the boxes of ``rows`` at ``level``."""
        scale = _FANOUT ** level
        q = self.level_q[level].array[rows]
        zl = z / scale
        return np.maximum(np.maximum(q - zl, zl - q - 1.0), 0.0).sum(axis=1) * (self.h * scale)

    def _best_first(self, w, e, z, rows, best, k):
        """Evaluate the cells ``rows`` (of ``cell_q``) nearest first, while they may win."""
        lb = self._lower_bounds(0, rows, z)
        order = np.argsort(lb, kind='stable')
        rows, lb = rows[order].tolist(), lb[order]
        keys, cells = self.cell_keys, self.cells
        start, chunk = 0, _CHUNK
        while start < len(rows) and lb[start] <= best:
            # The next cells in order, as many as may still win, in growing chunks.
            end = min(int(np.searchsorted(lb, best, side='right')), start + chunk)
            cand = list(itertools.chain.from_iterable(cells[keys[r]] for r in rows[start:end]))
            if cand:
                best, k = self._closest(w, e, cand, best, k)
            start, chunk = end, 4 * chunk
        return k, best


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
        self._grid = None
        self._n_gridded = 0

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

        Amortised O(1): the storage doubles when full, and the grid is sized again
        (in O(n)) when the layer has doubled since it last was.

        :param e: input, shape ``(n_inputs,)``.
        :return: index of the new neuron.
        """
        e = np.asarray(e, dtype=float).reshape(self.n_inputs)
        if self._n == len(self._w):
            grown = np.empty((2 * len(self._w), self.n_inputs))
            grown[:self._n] = self._w[:self._n]
            self._w = grown
        k = self._n
        self._w[k] = e
        self._n += 1
        if self._grid is not None and self._n <= 2 * self._n_gridded:
            self._grid.add(k, e)
        elif self._n > _SCAN_LIMIT:
            self._regrid()
        return k

    def _regrid(self):
        hint = None if self._grid is None else self._grid.h
        self._grid = _Grid(self.n_inputs)
        self._grid.build(self._w[:self._n], hint)
        self._n_gridded = self._n

    def adapt(self, k, e, rate):
        """Move prototype ``k`` toward ``e`` by ``rate`` (paper eq. 11)."""
        if rate == 0.0:
            return
        old = self._w[k].copy()
        self._w[k] += rate * (np.asarray(e, dtype=float) - self._w[k])
        if self._grid is not None:
            self._grid.move(k, old, self._w[k])

    def load(self, prototypes):
        """Replace all prototypes (used when restoring a checkpoint)."""
        prototypes = np.asarray(prototypes, dtype=float).reshape(-1, self.n_inputs)
        self._w = np.empty((max(64, len(prototypes)), self.n_inputs))
        self._w[:len(prototypes)] = prototypes
        self._n = len(prototypes)
        self._grid = None
        self._n_gridded = 0
        if self._n > _SCAN_LIMIT:
            self._regrid()

    # -- winner search ---------------------------------------------------------

    def winner(self, e):
        """
        Return the WTA winner for one input.

        :param e: input, shape ``(n_inputs,)``.
        :return: ``(k, activity)``; ``(-1, 0.0)`` when no neuron is recruited.
        """
        if self._n == 0:
            return -1, 0.0
        e = np.asarray(e, dtype=float).reshape(self.n_inputs)
        if self._grid is None:
            d = l1_distances(self._w[:self._n], e)
            k = int(np.argmin(d))
            best = d[k]
        else:
            k, best = self._grid.nearest(self._w, e)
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
        if self._grid is not None and n_samples * self._n > _BATCH_SCAN:
            found = [self._grid.nearest(self._w, e) for e in inputs]
            k = np.array([f[0] for f in found], dtype=int)
            best = np.array([f[1] for f in found], dtype=float)
            return k, 1.0 - best / self.n_inputs
        best = np.full(n_samples, np.inf)
        k = np.zeros(n_samples, dtype=int)
        # Scan in blocks of prototypes to bound temporary memory.
        block = max(1, 2 ** 22 // max(1, n_samples * self.n_inputs))
        for lo in range(0, self._n, block):
            hi = min(self._n, lo + block)
            d = np.abs(self._w[lo:hi][None, :, :] - inputs[:, None, :]).sum(axis=2)
            j = np.argmin(d, axis=1)
            dj = d[np.arange(n_samples), j]
            better = dj < best
            best = np.where(better, dj, best)
            k = np.where(better, lo + j, k)
        return k, 1.0 - best / self.n_inputs


def nearest_k(layer, e, k):
    """
    Return the ``k`` prototypes of ``layer`` nearest to ``e`` (L1), nearest first.

    Exact: ties go to the oldest prototype, as the winner search's do. The grid's
    shells answer an input among the prototypes; any other is scanned in full.

    :param layer: a :class:`SAW`.
    :param e: input, shape ``(n_inputs,)``.
    :param k: how many (fewer when the layer holds fewer).
    :return: ``(indices, distances)``, each ``(min(k, len(layer)),)``.
    """
    e = np.asarray(e, dtype=float).reshape(layer.n_inputs)
    k = min(int(k), len(layer))
    w = layer._w[:len(layer)]
    if k <= 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    if layer._grid is not None:
        found = layer._grid.nearest_k(w, e, k)
        if found is not None:
            return found
    return k_smallest(np.arange(len(w)), l1_distances(w, e), k)


def winners_at(layers, e):
    """
    Return the winner of each layer for one input, as ``[layer.winner(e) for layer in layers]``.

    For layers large enough to have a grid, the candidates in the input's own cell of
    every layer are scored in one numpy pass (the layers of a DSM all see the same
    input), then each layer finishes its search alone.

    :param layers: :class:`SAW` layers over the same input space.
    :param e: input, shape ``(n_inputs,)``.
    :return: list of ``(k, activity)``.
    """
    e = np.asarray(e, dtype=float).reshape(-1)
    out = [None] * len(layers)
    started = []
    for i, layer in enumerate(layers):
        start = layer._grid.start(e) if layer._grid is not None else None
        if start is None:
            out[i] = layer.winner(e)
        else:
            started.append((i, start))
    scored = [(i, start) for i, start in started if start[3]]
    if scored:
        for _, start in scored:
            start[3].sort()  # argmin's first of equal distances is then the oldest
        blocks = np.concatenate([layers[i]._w[start[3]] for i, start in scored])
        d = np.abs(blocks - e).sum(axis=1)
        lo = 0
        results = {}
        for i, start in scored:
            hi = lo + len(start[3])
            j = int(d[lo:hi].argmin())
            results[i] = (float(d[lo + j]), start[3][j])
            lo = hi
    for i, start in started:
        layer = layers[i]
        best, k = results[i] if start[3] else (np.inf, -1)
        k, best = layer._grid.finish(layer._w, e, start, best, k)
        out[i] = (k, 1.0 - float(best) / layer.n_inputs)
    return out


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
