"""The compiled loop of a nonlinear car: dampers, stops, lift-off and limits, step by step."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._kernel import BLOCK, _csr, _draw_block, _group, _pattern, _rows_narrow

__all__ = ["run_nonlinear", "N_EVENTS", "N_EXTRA"]

#: Per-car counters of :func:`run_nonlinear`: bump-stop hits, peak stop force (N), samples
#: with the wheel off the ground, longest flight (samples).
N_EVENTS = 4
#: Outputs the semi-active damper adds after the loop's: force (N), absorbed power (W),
#: damping command (N s/m).
N_EXTRA = 3


@njit(cache=True, nogil=True, inline="always")
def _stop_force(x1, bump, rebound, curve):
    """The stops' force in the actuator's sign (up on the body) at travel ``x1``, N."""
    if x1 < -bump:
        d = -x1 - bump
        sign = 1.0
    elif x1 > rebound:
        d = x1 - rebound
        sign = -1.0
    else:
        return 0.0
    last = curve.shape[0] - 1
    if d >= curve[last, 0]:
        slope = (curve[last, 1] - curve[last - 1, 1]) / (curve[last, 0] - curve[last - 1, 0])
        return sign * (curve[last, 1] + slope * (d - curve[last, 0]))
    return sign * np.interp(d, curve[:, 0], curve[:, 1])


@njit(cache=True, nogil=True)
def _run_car(F, G, H, J, seed, first, b, streams, sources, random_road, road_state, zr0,
             road_std, x0, w,
             warm, T, K, Bo, Do, force_out, Bf, Df, Bt, P, Co, limit, rate, semi, rule,
             hybrid, c_min, c_max, c_passive, c_start, pole, mean_lag, bump, rebound, curve, lift,
             weight, kt, dtlc_row, fourth, m_ptr, m_idx, n_ptr, n_idx, k_ptr, k_idx, p_ptr,
             p_idx, pi, pj, out, sumsq, peak, sum4, sumouter, finite, events):
    """One car of :func:`run_nonlinear` (the lane of ``_kernel._group`` of width 1)."""
    ns = F.shape[1]
    ny = H.shape[1]
    ne = N_EXTRA if semi else 0
    keep = out.shape[0] > 0
    held = pi.shape[0] > 0
    nl, z, st = _group(F, G, H, J, seed, first, b, 1, streams, random_road, road_state,
                       zr0, road_std, x0)
    M = _csr(F, G, m_ptr, m_idx, b, 1, 1)
    N = _csr(H, J, n_ptr, n_idx, b, 1, 1)
    Pl = _csr(P, P[:, :, :0], p_ptr, p_idx, b, 1, 1)
    Kl = np.zeros((1, K.shape[2], 1))
    Kl[:, :, 0] = K[b]
    nxt = np.empty((ns, 1))
    y = np.empty((ny, 1))
    s = np.zeros((P.shape[1], 1))
    yy = np.zeros(ny + ne)
    so = np.zeros(pi.shape[0])
    nd = G.shape[2]
    buf = np.zeros((BLOCK, nd, 1))
    sq = np.zeros(ny + ne)
    pk = np.zeros(ny + ne)
    q4 = 0.0
    c_state = c_start
    v_prev = 0.0
    touching = False
    flight = 0
    hits = 0
    stop_peak = 0.0
    lifted = 0
    longest = 0
    for k0 in range(0, warm + T, BLOCK):
        nk = min(BLOCK, warm + T - k0)
        _draw_block(st, sources, w, k0, nk, buf, 1)
        for kk in range(nk):
            k = k0 + kk
            for j in range(nd):
                z[ns + j, 0] = buf[kk, j, 0]
            record = k >= warm
            if record:
                _rows_narrow(N, n_ptr, n_idx, z, y)
                if held:
                    _rows_narrow(Pl, p_ptr, p_idx, z, s)
            _rows_narrow(M, m_ptr, m_idx, z, nxt)
            u = 0.0
            for p in range(k_ptr[0], k_ptr[1]):
                u += Kl[0, k_idx[p], 0] * z[k_idx[p], 0]
            v_rel = z[2, 0] - z[3, 0]
            c_mean = 0.0
            c_cmd = 0.0
            if semi:
                # the force the law asks of the damper in place of the passive one
                wanted = u - c_passive * v_rel
                if rule == 1:
                    c_cmd = c_max if wanted * v_rel < 0.0 else c_min
                elif rule == 2:
                    # each hook's force only where it dissipates, then their blend clipped
                    sky = z[2, 0] if z[2, 0] * v_rel > 0.0 else 0.0
                    ground = -z[3, 0] if z[3, 0] * v_rel < 0.0 else 0.0
                    want = hybrid[0] * sky + hybrid[1] * ground
                    c_cmd = min(max(want / v_rel, c_min), c_max) if v_rel != 0.0 else c_min
                elif v_rel != 0.0:
                    c_cmd = min(max(-wanted / v_rel, c_min), c_max)
                else:
                    c_cmd = c_min
                # the lag's mean over the step, then its value at the step's end
                c_mean = c_cmd + (c_state - c_cmd) * mean_lag
                c_state = c_cmd + (c_state - c_cmd) * pole
                v = (c_passive - c_mean) * v_rel
            else:
                v = min(max(u, -limit), limit)
                v = min(max(v, v_prev - rate), v_prev + rate)
                v_prev = v
            delta = v - u
            fs = _stop_force(z[0, 0], bump, rebound, curve)
            ft = 0.0
            if lift:
                # the tyre cannot pull: beyond the static load the wheel flies
                excess = kt * z[1, 0] - weight[b]
                if excess > 0.0:
                    ft = excess
            for i in range(ns):
                nxt[i, 0] += Bo[b, i, 0] * delta + Bf[b, i, 0] * fs + Bt[b, i, 0] * ft
            if record:
                for i in range(ny):
                    y[i, 0] += Do[b, i, 0] * delta + Df[b, i, 0] * fs
                if force_out >= 0:
                    y[force_out, 0] = v
                if ft > 0.0:
                    y[dtlc_row, 0] = 1.0
                if held:
                    for i in range(s.shape[0]):
                        s[i, 0] += Co[b, i, 0] * delta + Co[b, i, 1] * fs + Co[b, i, 2] * ft
                for i in range(ny):
                    yy[i] = y[i, 0]
                if semi:
                    yy[ny] = -c_mean * v_rel
                    yy[ny + 1] = c_mean * v_rel * v_rel
                    yy[ny + 2] = c_cmd
                for i in range(ny + ne):
                    sq[i] += yy[i] * yy[i]
                    a = abs(yy[i])
                    if a > pk[i]:
                        pk[i] = a
                if held:
                    for p in range(pi.shape[0]):
                        so[p] += s[pi[p], 0] * s[pj[p], 0]
                if fourth >= 0:
                    v2 = yy[fourth] * yy[fourth]
                    q4 += v2 * v2
                if keep:
                    for i in range(ny + ne):
                        out[b, i, k - warm] = yy[i]
                if fs != 0.0:
                    if not touching:
                        hits += 1
                    if abs(fs) > stop_peak:
                        stop_peak = abs(fs)
                if ft > 0.0:
                    lifted += 1
                    flight += 1
                    if flight > longest:
                        longest = flight
                else:
                    flight = 0
            touching = fs != 0.0
            for i in range(ns):
                z[i, 0] = nxt[i, 0]
    ok = np.isfinite(q4)
    if sum4.shape[0] > 0:
        sum4[b] = q4
    for i in range(ny + ne):
        sumsq[b, i] = sq[i]
        peak[b, i] = pk[i]
        if not (np.isfinite(sq[i]) and np.isfinite(pk[i])):
            ok = False
    for p in range(so.shape[0]):
        sumouter[b, p] = so[p]
    finite[b] = ok
    events[b, 0] = hits
    events[b, 1] = stop_peak
    events[b, 2] = lifted
    events[b, 3] = longest


@njit(cache=True, nogil=True, parallel=True)
def run_nonlinear(F, G, H, J, seed, first, streams, sources, random_road, road_state, zr0,
                  road_std, x0, w,
                  warm, T, K, Bo, Do, force_out, Bf, Df, Bt, P, Co, limit, rate, semi,
                  rule, hybrid, c_min, c_max, c_passive, c_start, pole, mean_lag, bump, rebound,
                  curve, lift, weight, kt, dtlc_row, fourth, pi, pj, out, sumsq, peak,
                  sum4, sumouter, finite, events):
    """Simulate nonlinear cars ``first ..``, one car per ``prange`` iteration.

    The linear part of each step is ``_kernel``'s (the same matrices, the same per-car
    road and noise streams, the same sums in the same order); at each sample the law's
    command ``u = K [xi; d]`` becomes the force that acts, ``v``: clipped at ``limit`` and
    moved by at most ``rate`` per step, or, with ``semi``, the force of a damper
    ``c in [c_min, c_max]`` in place of the passive ``c_passive`` (``v`` is then the
    damper's force minus the passive damper's), by ``rule`` (0 clipped-optimal, 1 on/off,
    2 the hybrid's blend of sky-hook and groundhook, gains ``hybrid``), through a lag of discrete ``pole`` (the force uses its step mean, ``c_cmd +
    (c - c_cmd) mean_lag``). ``v - u`` enters the states through ``Bo`` and the outputs
    through ``Do``, as a force limit does in ``_kernel``. The stops' force (clearances
    ``bump``, ``rebound``; force-deflection ``curve``) enters through ``Bf``, ``Df``;
    with ``lift``, the tyre's pull beyond the static load ``weight`` is cancelled by a
    wheel force through ``Bt``, and output ``dtlc_row`` is the load the tyre carries (1
    in flight). All three are held over the step: ``Co`` (n, m, 3) moves the held
    quantities ``P [xi; d]``. Inactive elements add exact zeros, so such a car's numbers
    are the linear kernel's. ``events`` (n, :data:`N_EVENTS`) counts over the recorded
    steps; with ``semi`` the outputs gain :data:`N_EXTRA` rows.
    """
    m_ptr, m_idx = _pattern(F, G)
    n_ptr, n_idx = _pattern(H, J)
    k_ptr, k_idx = _pattern(K, K[:, :, :0])
    p_ptr, p_idx = _pattern(P, P[:, :, :0])
    for b in prange(F.shape[0]):
        _run_car(F, G, H, J, seed, first, b, streams, sources, random_road, road_state, zr0,
                 road_std, x0, w, warm, T, K, Bo, Do, force_out, Bf, Df, Bt, P, Co, limit, rate, semi,
                 rule, hybrid, c_min, c_max, c_passive, c_start, pole, mean_lag, bump, rebound,
                 curve, lift, weight, kt, dtlc_row, fourth, m_ptr, m_idx, n_ptr, n_idx,
                 k_ptr, k_idx, p_ptr, p_idx, pi, pj, out, sumsq, peak, sum4, sumouter,
                 finite, events)
