"""Compiled inner loops of the simulator (Numba); the only place that steps in time."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["run_series", "run_stats"]


@njit(cache=True, fastmath=False, nogil=True)
def _step_outputs(Hb, Jb, xi, d, y):
    ny, ns = Hb.shape
    for i in range(ny):
        acc = 0.0
        for j in range(ns):
            acc += Hb[i, j] * xi[j]
        for j in range(d.shape[0]):
            acc += Jb[i, j] * d[j]
        y[i] = acc


@njit(cache=True, fastmath=False, nogil=True)
def _step_state(Fb, Gb, xi, d, nxt):
    ns = Fb.shape[0]
    for i in range(ns):
        acc = 0.0
        for j in range(ns):
            acc += Fb[i, j] * xi[j]
        for j in range(d.shape[0]):
            acc += Gb[i, j] * d[j]
        nxt[i] = acc


@njit(cache=True, nogil=True)
def _load_inputs(road, road_offset, noise, b, k, d):
    d[0] = road[0 if road.shape[0] == 1 else b, k + road_offset]
    if noise.shape[0] > 0:
        d[1] = noise[b, k, 0]
        d[2] = noise[b, k, 1]
    else:
        d[1] = 0.0
        d[2] = 0.0


@njit(cache=True, nogil=True)
def run_series(F, G, H, J, xi0, road, road_offset, noise, warm, out):
    """Simulate every car; store the outputs of steps ``warm ..`` in ``out`` (nb, ny, T)."""
    nb, ns, _ = F.shape
    T = out.shape[2]
    xi = np.empty(ns)
    nxt = np.empty(ns)
    d = np.empty(3)
    y = np.empty(H.shape[1])
    for b in range(nb):
        xi[:] = xi0[b]
        for k in range(warm + T):
            _load_inputs(road, road_offset, noise, b, k, d)
            if k >= warm:
                _step_outputs(H[b], J[b], xi, d, y)
                out[b, :, k - warm] = y
            _step_state(F[b], G[b], xi, d, nxt)
            xi[:] = nxt


@njit(cache=True, nogil=True)
def run_stats(F, G, H, J, xi0, road, road_offset, noise, warm, T, sumsq, peak, finite):
    """Simulate every car and keep only the RMS and peak of each output (streamed)."""
    nb, ns, _ = F.shape
    ny = H.shape[1]
    xi = np.empty(ns)
    nxt = np.empty(ns)
    d = np.empty(3)
    y = np.empty(ny)
    for b in range(nb):
        xi[:] = xi0[b]
        for i in range(ny):
            sumsq[b, i] = 0.0
            peak[b, i] = 0.0
        for k in range(warm + T):
            _load_inputs(road, road_offset, noise, b, k, d)
            if k >= warm:
                _step_outputs(H[b], J[b], xi, d, y)
                for i in range(ny):
                    sumsq[b, i] += y[i] * y[i]
                    a = abs(y[i])
                    if a > peak[b, i]:
                        peak[b, i] = a
            _step_state(F[b], G[b], xi, d, nxt)
            xi[:] = nxt
        ok = True
        for i in range(ny):
            if not np.isfinite(sumsq[b, i]):
                ok = False
        finite[b] = ok
