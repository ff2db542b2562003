"""Binary min-heap with lazy deletion over flat arrays (numba kernels).

The heap holds entries ``(key1, key2, state)`` in three parallel arrays and orders them
lexicographically by ``(key1, key2)``. There is no decrease-key: a planner pushes a new entry
whenever a state's key changes and, when an entry reaches the top, checks it against the
state's current data (each planner has its own validity rule) and drops it if stale. Keys are
path costs [m].

The arrays grow by doubling; every push returns the (possibly new) arrays and the new size,
so callers keep ``hk1, hk2, hid, n = heap_push(hk1, hk2, hid, n, ...)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["heap_move", "heap_new", "heap_pop", "heap_push", "heap_set", "key_less"]


@njit(cache=True)
def heap_new(capacity):
    """Empty heap arrays ``(key1[float64], key2[float64], state[int64])`` of a capacity."""
    cap = max(16, capacity)
    return np.empty(cap, np.float64), np.empty(cap, np.float64), np.empty(cap, np.int64)


@njit(cache=True, inline="always")
def key_less(a1, a2, b1, b2):
    """Lexicographic ``(a1, a2) < (b1, b2)``."""
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True, inline="always")
def heap_move(hk1, hk2, hid, dst, src):
    """Copy entry ``src`` to slot ``dst``."""
    hk1[dst] = hk1[src]
    hk2[dst] = hk2[src]
    hid[dst] = hid[src]


@njit(cache=True, inline="always")
def heap_set(hk1, hk2, hid, i, k1, k2, s):
    """Write entry ``(k1, k2, s)`` to slot ``i``."""
    hk1[i] = k1
    hk2[i] = k2
    hid[i] = s


@njit(cache=True)
def heap_push(hk1, hk2, hid, n, k1, k2, s):
    """Insert ``(k1, k2, s)``; returns ``(hk1, hk2, hid, n + 1)`` (arrays may be new)."""
    if n >= hk1.shape[0]:
        cap = 2 * hk1.shape[0]
        a1 = np.empty(cap, np.float64)
        a2 = np.empty(cap, np.float64)
        a3 = np.empty(cap, np.int64)
        a1[:n] = hk1[:n]
        a2[:n] = hk2[:n]
        a3[:n] = hid[:n]
        hk1, hk2, hid = a1, a2, a3
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if not key_less(k1, k2, hk1[p], hk2[p]):
            break
        heap_move(hk1, hk2, hid, i, p)
        i = p
    heap_set(hk1, hk2, hid, i, k1, k2, s)
    return hk1, hk2, hid, n + 1


@njit(cache=True)
def heap_pop(hk1, hk2, hid, n):
    """Remove the top entry (read ``hk1[0], hk2[0], hid[0]`` first); returns the new size."""
    n -= 1
    if n <= 0:
        return 0
    k1 = hk1[n]
    k2 = hk2[n]
    s = hid[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        r = c + 1
        if r < n and key_less(hk1[r], hk2[r], hk1[c], hk2[c]):
            c = r
        if not key_less(hk1[c], hk2[c], k1, k2):
            break
        heap_move(hk1, hk2, hid, i, c)
        i = c
    heap_set(hk1, hk2, hid, i, k1, k2, s)
    return n
