"""Kernels of the ``"or-opt"`` TSP backend: 2-opt and Or-opt with neighbour lists and don't-look
bits, iterated with seeded segment-swap kicks (an iterated local search).

Plain Python at import; :mod:`skyloc.planning.tsp` compiles them with numba on the first solve.
Why hand-written: no maintained Python package offers a seeded, kick-count-stopped local search
(fast-tsp 0.2.2 has neither a seed nor a count stop, LKH is non-commercial); the whole search is
local (k nearest neighbours, no distance matrix), so memory is O(m k).

The tour is an array ``t`` with positions ``pos`` (cyclic; rotated to start at node 0 at the end).
Every change is a 2-opt exchange :func:`_move2`, i.e. a reversal of the shorter side of the
cycle, written to a journal so that a kick whose local search does not improve the tour is undone
exactly by replaying the reversals backwards.
"""

from __future__ import annotations

import math

import numpy as np


def _d(x, y, i, j):
    return math.sqrt((x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2)


def _wrap(p, n):
    """p mod n for p in [-n, 2n) (a branch, cheaper than an integer division in the hot loops)."""
    if p >= n:
        return p - n
    if p < 0:
        return p + n
    return p


def _reverse(t, pos, i, j):
    """Reverse the cyclic stretch of positions i..j (forward), or its complement if shorter.

    Both give the same cycle; the choice depends only on (i, j), so calling it again undoes it.
    """
    n = t.shape[0]
    length = _wrap(j - i, n) + 1
    if 2 * length > n:
        i, j = _wrap(j + 1, n), _wrap(i - 1, n)
        length = n - length
    for _ in range(length // 2):
        a, b = t[i], t[j]
        t[i] = b
        pos[b] = i
        t[j] = a
        pos[a] = j
        i = _wrap(i + 1, n)
        j = _wrap(j - 1, n)


def _move2(t, pos, x, y, u, v, jr, jn):
    """Replace tour edges (x, y), (u, v) by (x, u), (y, v); y follows x and v follows u in one
    orientation. Returns the new journal length (the reversal is recorded in ``jr``)."""
    n = t.shape[0]
    if t[_wrap(pos[x] + 1, n)] == y:
        i, j = pos[y], pos[u]
    else:
        i, j = pos[u], pos[y]
    _reverse(t, pos, i, j)
    jr[jn, 0] = i
    jr[jn, 1] = j
    return jn + 1


def _push(queue, qh, qt, active, node):
    """Append ``node`` to the circular work queue unless it is already there."""
    if not active[node]:
        active[node] = True
        queue[qt % queue.shape[0]] = node
        qt += 1
    return qt


def _in_seg(t, pos, s1, length, c):
    """Whether node c lies in the ``length`` nodes from s1 forward."""
    n = t.shape[0]
    return _wrap(pos[c] - pos[s1], n) < length


def _improve_node(x, y, t, pos, nb, nbd, a, eps, jr, jn, touched):
    """Apply the first improving 2-opt or Or-opt move around node a.

    Returns (delta, journal length); delta = 0 when none improves. ``touched`` (6,) receives the
    end nodes of the changed edges (-1: unused).
    """
    n = t.shape[0]
    k = nb.shape[1]
    for r in range(6):
        touched[r] = -1
    # 2-opt, both tour neighbours of a
    for side in range(2):
        if side == 0:
            b = t[_wrap(pos[a] + 1, n)]
        else:
            b = t[_wrap(pos[a] - 1, n)]
        dab = _d(x, y, a, b)
        for q in range(k):
            c = nb[a, q]
            dac = nbd[a, q]
            if dab - dac <= eps:
                break
            if side == 0:
                e = t[_wrap(pos[c] + 1, n)]
            else:
                e = t[_wrap(pos[c] - 1, n)]
            if c == b or e == a:
                continue
            delta = dac + _d(x, y, b, e) - dab - _d(x, y, c, e)
            if delta < -eps:
                if side == 0:
                    jn = _move2(t, pos, a, b, c, e, jr, jn)
                else:
                    jn = _move2(t, pos, b, a, e, c, jr, jn)
                touched[0], touched[1], touched[2], touched[3] = a, b, c, e
                return delta, jn
    # Or-opt: move a segment of 1-3 nodes with a at one end between two other tour neighbours
    for length in range(1, 4):
        if n < length + 5:
            break
        for end in range(2):
            if end == 0:
                s1 = a
                s2 = t[_wrap(pos[a] + length - 1, n)]
            else:
                s2 = a
                s1 = t[_wrap(pos[a] - length + 1, n)]
            if length == 1 and end == 1:
                continue
            p = t[_wrap(pos[s1] - 1, n)]
            nx = t[_wrap(pos[s2] + 1, n)]
            remove = _d(x, y, p, s1) + _d(x, y, s2, nx) - _d(x, y, p, nx)
            if remove <= eps:
                continue
            for which in range(2):
                e0 = s1 if which == 0 else s2
                for q in range(k):
                    c = nb[e0, q]
                    if nbd[e0, q] >= remove:
                        break
                    if _in_seg(t, pos, s1, length, c):
                        continue
                    for edge in range(2):
                        if edge == 0:
                            u, v = c, t[_wrap(pos[c] + 1, n)]
                        else:
                            u, v = t[_wrap(pos[c] - 1, n)], c
                        if u == nx or v == p or u == p or v == nx:
                            continue
                        if _in_seg(t, pos, s1, length, u) or _in_seg(t, pos, s1, length, v):
                            continue
                        duv = _d(x, y, u, v)
                        add_rev = _d(x, y, u, s2) + _d(x, y, s1, v) - duv
                        add_fwd = _d(x, y, u, s1) + _d(x, y, s2, v) - duv
                        fwd = length > 1 and add_fwd < add_rev
                        add = add_fwd if fwd else add_rev
                        if remove - add > eps:
                            # u -> s2..s1 -> v in three 2-opt exchanges (two when reversed)
                            jn = _move2(t, pos, p, s1, u, v, jr, jn)
                            jn = _move2(t, pos, p, u, nx, s2, jr, jn)
                            if fwd:
                                jn = _move2(t, pos, u, s2, s1, v, jr, jn)
                            touched[0], touched[1], touched[2] = p, nx, s1
                            touched[3], touched[4], touched[5] = s2, u, v
                            return add - remove, jn
    return 0.0, jn


def _local_search(x, y, t, pos, nb, nbd, eps, queue, qh, qt, active, jr, jn, max_moves):
    """Process the work queue until empty (a local optimum around the queued nodes) or until
    ``max_moves`` moves or a full journal. Returns (delta, journal length, complete)."""
    total = 0.0
    moves = 0
    cap = jr.shape[0] - 3
    touched = np.empty(6, np.int64)
    while qh < qt:
        a = queue[qh % queue.shape[0]]
        qh += 1
        active[a] = False
        while True:
            if moves >= max_moves or jn >= cap:
                while qh < qt:                      # leave the bits clean for the next call
                    active[queue[qh % queue.shape[0]]] = False
                    qh += 1
                return total, jn, False
            delta, jn = _improve_node(x, y, t, pos, nb, nbd, a, eps, jr, jn, touched)
            if delta == 0.0:
                break
            total += delta
            moves += 1
            for r in range(6):
                if touched[r] >= 0 and touched[r] != a:
                    qt = _push(queue, qh, qt, active, touched[r])
    return total, jn, True


def _tour_len(x, y, t):
    n = t.shape[0]
    s = 0.0
    for i in range(n):
        s += _d(x, y, t[i], t[(i + 1) % n])
    return s


def _solve(x, y, t, nb, nbd, eps, kicks, seed, max_seg, max_moves, descend, patience, stall):
    """Local search from tour t (modified in place, if ``descend``), then up to ``kicks`` seeded
    segment-swap kicks, each kept only if the tour gets shorter; t is returned rotated to start
    at node 0. ``nbd`` holds the distances to the neighbours ``nb``. The kicks stop early once
    ``patience`` kicks in a row (counting the ``stall`` ones before this call; 0: never) have not
    shortened the tour, a rule on the seeded sequence only, hence reproducible.
    Returns (length of the tour, kicks in a row without a gain at the end)."""
    n = t.shape[0]
    np.random.seed(seed)
    pos = np.empty(n, np.int64)
    for i in range(n):
        pos[t[i]] = i
    queue = np.empty(n + 8, np.int64)
    active = np.zeros(n, np.bool_)
    jr = np.empty((4096, 2), np.int64)
    qt = 0
    for i in range(n):
        qt = _push(queue, 0, qt, active, t[i])
    qh = 0
    if not descend:
        for i in range(n):
            active[i] = False
        qt = 0
    # first descent: repeat until a complete pass (the journal is only needed for kicks)
    while descend:
        _, jn, done = _local_search(x, y, t, pos, nb, nbd, eps, queue, qh, qt, active, jr, 0, max_moves)
        qh = qt = 0
        if done:
            break
        for i in range(n):
            qt = _push(queue, 0, qt, active, t[i])
    if n < 8:
        kicks = 0
    seg_max = min(max_seg, n // 4)
    for _ in range(kicks):
        if patience > 0 and stall >= patience:
            break
        # swap the adjacent segments A = t[i+1 .. i+l1], B = t[i+l1+1 .. i+l1+l2] (three reversals)
        i = np.random.randint(0, n)
        l1 = np.random.randint(1, seg_max + 1)
        l2 = np.random.randint(1, seg_max + 1)
        a0, a1 = t[(i + 1) % n], t[(i + l1) % n]
        b0, b1 = t[(i + l1 + 1) % n], t[(i + l1 + l2) % n]
        pi, nx = t[i], t[(i + l1 + l2 + 1) % n]
        delta = (_d(x, y, pi, b0) + _d(x, y, b1, a0) + _d(x, y, a1, nx)
                 - _d(x, y, pi, a0) - _d(x, y, a1, b0) - _d(x, y, b1, nx))
        jn = 0
        for lo, hi in (((i + 1) % n, (i + l1 + l2) % n), ((i + 1) % n, (i + l2) % n),
                       ((i + l2 + 1) % n, (i + l1 + l2) % n)):
            _reverse(t, pos, lo, hi)
            jr[jn, 0] = lo
            jr[jn, 1] = hi
            jn += 1
        qh = qt = 0
        for node in (pi, a0, a1, b0, b1, nx):
            qt = _push(queue, qh, qt, active, node)
        gain, jn, _ = _local_search(x, y, t, pos, nb, nbd, eps, queue, qh, qt, active, jr, jn, max_moves)
        if delta + gain >= -eps:
            for r in range(jn - 1, -1, -1):
                _reverse(t, pos, jr[r, 0], jr[r, 1])
            stall += 1
        else:
            stall = 0
    # rotate so node 0 comes first
    out = np.empty(n, np.int64)
    s = pos[0]
    for i in range(n):
        out[i] = t[(s + i) % n]
    t[:] = out
    return _tour_len(x, y, t), stall
