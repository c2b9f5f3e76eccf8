"""Fewer arguments per compiled call: the detector's own arrays packed in one buffer each.

The detector runs once per sensor sample, called from Python, and its kernels take a dozen
arrays each (state, buffers, tables, parameters). Each array argument of a compiled call is
typed and unboxed on every call (measured on this machine: about 0.05 us each beyond a fixed
0.15 us per call; the arithmetic of a sample is of the same order). So the arrays that live
as long as the detector are laid out at construction in one float64 buffer per object, the
estimator's and the isolator's; the objects keep views of it under their old names (what
Python reads or writes in them, outputs, probe state, the isolator's restart and latch, is
what the kernels see), and a kernel call passes that buffer and the sample's own signals. The
counters (outputs or namings so far, samples so far) live in the buffers too, advanced by the
kernels: each scalar argument, and a tuple returned, costs Python time as well. (A structref
holding the arrays was measured too: it is typed through Python on every call, about 0.45 us,
no cheaper than the arrays it saves.)

The kernels here rebuild the views from the buffer's header and call the estimator's and the
isolator's kernels unchanged; ``flown_paper`` / ``flown_robust`` run both for one sample, in the
order the separate calls had (the estimator, then the isolator on the estimator's outputs of
this sample).

Numba's cache keys a compiled function on its own file only, and the code of the kernels it
calls is compiled into it: after an edit of estimator.py, robust.py, isolation.py, airdata.py
or isa.py these kernels (like robust_step after an edit of estimator.py) keep running the old
code until their cache entries go (jitcache drops them at import when any source changed).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .estimator import _detector_step
from .isolation import _isolate_step
from .robust import _UNC, robust_step

_HEAD = 4  # header entries per packed array: offset, then up to three dimensions

# Slots of the estimator's buffer (FailureDetector) and of the isolator's (FaultIsolator)
E_STATE, E_RING, E_OUT, E_AIR, E_DELTA, E_FLOW, E_CH, E_META, E_PAR, E_COUNT = range(10)
I_STATE, I_KINDS, I_LOG, I_META, I_PAR, I_PROBING, I_COUNT = range(7)


def pack(arrays: list[np.ndarray], dtype: type = np.float64
         ) -> tuple[np.ndarray, list[np.ndarray]]:
    """One buffer of ``dtype`` (float64, or int64 for integer arrays): a header of the arrays'
    layout, then copies of them (of that dtype, at most 3 dimensions); and views of it shaped
    as the arrays, in order."""
    arrays = [np.asarray(a) for a in arrays]
    for a in arrays:
        if a.ndim > 3 or a.dtype != dtype:
            raise ValueError(f"cannot pack an array of {a.ndim} dimensions, {a.dtype}")
    head = _HEAD * len(arrays)
    buf = np.zeros(head + sum(a.size for a in arrays), dtype=dtype)
    views = []
    off = head
    for j, a in enumerate(arrays):
        buf[_HEAD * j:_HEAD * (j + 1)] = (off, *a.shape, *(0,) * (3 - a.ndim))
        v = buf[off:off + a.size].reshape(a.shape)
        v[...] = a
        views.append(v)
        off += a.size
    return buf, views


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _v1(buf, j):
    o = int(buf[_HEAD * j])
    return buf[o:o + int(buf[_HEAD * j + 1])]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _v2(buf, j):
    o = int(buf[_HEAD * j])
    a = int(buf[_HEAD * j + 1])
    b = int(buf[_HEAD * j + 2])
    return buf[o:o + a * b].reshape((a, b))


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _v3(buf, j):
    o = int(buf[_HEAD * j])
    a = int(buf[_HEAD * j + 1])
    b = int(buf[_HEAD * j + 2])
    c = int(buf[_HEAD * j + 3])
    return buf[o:o + a * b * c].reshape((a, b, c))


@njit(cache=True, nogil=True, error_model="numpy")
def paper_sample(eb, events, cur, pos, fs):
    """The paper method's kernel on one sample; returns the new output count."""
    c = _v1(eb, E_COUNT)  # outputs so far, samples so far
    n = _detector_step(_v2(eb, E_STATE), _v3(eb, E_RING), _v2(eb, E_OUT), events,
                       int(c[0]), int(c[1]), cur, pos, fs, _v1(eb, E_AIR), _v2(eb, E_DELTA),
                       _v2(eb, E_FLOW), _v3(eb, E_CH), _v2(eb, E_META), _v1(eb, E_PAR))
    c[0] = n
    c[1] += 1.0
    return n


@njit(cache=True, nogil=True, error_model="numpy")
def robust_sample(eb, events, cur, pos, fs):
    """The robust method's kernel on one sample; returns the new output count."""
    c = _v1(eb, E_COUNT)
    n = robust_step(_v2(eb, E_STATE), _v2(eb, E_OUT), events, int(c[0]), int(c[1]), cur, pos,
                    fs, _v1(eb, E_AIR), _v2(eb, E_DELTA), _v2(eb, E_FLOW), _v3(eb, E_CH),
                    _v2(eb, E_META), _v1(eb, E_PAR))
    c[0] = n
    c[1] += 1.0
    return n


@njit(cache=True, nogil=True, error_model="numpy")
def isolate_sample(ib, cur, pos, cmd, i_model, f_est, observable, grade, noise):
    """The isolator's kernel on one sample; returns the new naming count."""
    c = _v1(ib, I_COUNT)  # namings so far, samples so far
    n = _isolate_step(_v2(ib, I_STATE), _v1(ib, I_KINDS), _v2(ib, I_LOG), int(c[0]),
                      int(c[1]), cur, pos, cmd, i_model, f_est, observable, grade, noise,
                      _v1(ib, I_PROBING), _v2(ib, I_META), _v1(ib, I_PAR))
    c[0] = n
    c[1] += 1.0
    return n


@njit(cache=True, nogil=True, error_model="numpy")
def _isolate_after(eb, ib, cur, pos, cmd, n_before, uncertainty):
    out = _v2(eb, E_OUT)  # rows: current_model_a, failure_est, grade, observable, noise_3sigma
    n_iso = isolate_sample(ib, cur, pos, cmd, out[0], out[1], out[3], out[2], uncertainty)
    return int(_v1(eb, E_COUNT)[0]) + n_iso - n_before


@njit(cache=True, nogil=True, error_model="numpy")
def flown_paper(eb, ib, events, cur, pos, cmd, fs):
    """Estimator (paper) then isolator on one sample; returns how many outputs and namings
    this sample added (0 on almost every sample: nothing for Python to collect)."""
    n_before = int(_v1(eb, E_COUNT)[0] + _v1(ib, I_COUNT)[0])
    paper_sample(eb, events, cur, pos, fs)
    return _isolate_after(eb, ib, cur, pos, cmd, n_before, _v2(eb, E_OUT)[4])


@njit(cache=True, nogil=True, error_model="numpy")
def flown_robust(eb, ib, events, cur, pos, cmd, fs):
    """Estimator (robust) then isolator on one sample; returns as flown_paper."""
    n_before = int(_v1(eb, E_COUNT)[0] + _v1(ib, I_COUNT)[0])
    robust_sample(eb, events, cur, pos, fs)
    # the isolator's tests read the estimate's whole uncertainty, not its noise alone
    return _isolate_after(eb, ib, cur, pos, cmd, n_before, _v2(eb, E_STATE)[_UNC])
