"""Several float64 arrays in one buffer, so a compiled call from Python takes one argument.

Each array argument of a numba call from Python is typed and unboxed on every call (tens of
nanoseconds each), and the lockstep's step touches some twenty arrays: the actuator bank's,
the sensor suite's and its own. Each of those objects therefore keeps its arrays in one
buffer laid out by ``pack`` (a header giving each array's offset and shape, then the arrays)
and works on views of it under their usual names; a kernel rebuilds the views from the
header with ``view1`` .. ``view4``, the slot being the array's position in the list packed
(each object names its slots after its arrays, in the order it packs them).

Buffers nest: the lockstep packs the bank's, the suite's and its own buffers, with the
record, into one, and each object moves onto its part of it (``unpack`` rebuilds the views
of a buffer copied elsewhere), so that its step kernel takes a single array.
"""

from __future__ import annotations

import numpy as np
from numba import njit

HEAD = 5  # header entries per array: its offset, then up to four dimensions


def pack(arrays: list[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
    """One float64 buffer: the header, then copies of ``arrays`` (at most 4 dimensions); and
    views of it shaped as the arrays, in order."""
    arrays = [np.asarray(a, dtype=np.float64) for a in arrays]
    for a in arrays:
        if a.ndim > 4 or 0 in a.shape:
            raise ValueError(f"cannot pack an array of shape {a.shape} (at most 4 "
                             f"dimensions, none of them empty)")
    head = HEAD * len(arrays)
    buf = np.zeros(head + sum(a.size for a in arrays))
    views = []
    off = head
    for j, a in enumerate(arrays):
        buf[HEAD * j:HEAD * (j + 1)] = (off, *a.shape, *(0,) * (4 - a.ndim))
        v = buf[off:off + a.size].reshape(a.shape)
        v[...] = a
        views.append(v)
        off += a.size
    return buf, views


def unpack(buf: np.ndarray, n: int) -> list[np.ndarray]:
    """Views of the ``n`` arrays ``pack`` laid out in ``buf`` (itself, or a copy of it
    anywhere: the header's offsets count from the buffer's start)."""
    views = []
    for j in range(n):
        off, *dims = (int(x) for x in buf[HEAD * j:HEAD * (j + 1)])
        shape = tuple(dims[:next((i for i, d in enumerate(dims) if d == 0), len(dims))])
        size = int(np.prod(shape)) if shape else 0
        views.append(buf[off:off + size].reshape(shape))
    return views


_JIT = {"cache": True, "nogil": True, "inline": "always", "error_model": "numpy"}


@njit(**_JIT)
def view1(buf, j):
    o = int(buf[HEAD * j])
    return buf[o:o + int(buf[HEAD * j + 1])]


@njit(**_JIT)
def view2(buf, j):
    o = int(buf[HEAD * j])
    a = int(buf[HEAD * j + 1])
    b = int(buf[HEAD * j + 2])
    return buf[o:o + a * b].reshape((a, b))


@njit(**_JIT)
def view3(buf, j):
    o = int(buf[HEAD * j])
    a = int(buf[HEAD * j + 1])
    b = int(buf[HEAD * j + 2])
    c = int(buf[HEAD * j + 3])
    return buf[o:o + a * b * c].reshape((a, b, c))


@njit(**_JIT)
def view4(buf, j):
    o = int(buf[HEAD * j])
    a = int(buf[HEAD * j + 1])
    b = int(buf[HEAD * j + 2])
    c = int(buf[HEAD * j + 3])
    d = int(buf[HEAD * j + 4])
    return buf[o:o + a * b * c * d].reshape((a, b, c, d))
