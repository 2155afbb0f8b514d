"""Compiled inner loops of the simulator (Numba); the only place that steps in time."""

from __future__ import annotations

import functools
import threading

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import config
from numba.extending import intrinsic

# NumPy's ziggurat tables for the standard normal (Numba ships a copy of them for its own
# Generator support); the tests check every draw against NumPy itself.
from numba.np.random._constants import fi_double, ki_double, wi_double

try:  # numba's own fingerprint of an argument's type (not a public API: optional)
    from numba._dispatcher import compute_fingerprint as _compute_fingerprint
except ImportError:  # pragma: no cover - a numba without it asks typeof instead
    _compute_fingerprint = None

__all__ = [
    "BLOCK",
    "LANES",
    "DETERMINISTIC",
    "ZERO",
    "seed_words",
    "stream_states",
    "uniforms",
    "normals",
    "run_lanes",
    "run_narrow",
    "compiled_on_disk",
    "set_compile_notice",
]

#: Time steps whose random numbers are drawn together before they are used.
BLOCK = 256
#: Cars stepped side by side in SIMD lanes (four 512-bit registers of float64).
LANES = 32
#: Recorded steps whose held quantities are kept before their products are summed.
HELD_STEPS = 16

# SeedSequence (numpy/random/bit_generator.pyx), in 64-bit integers masked to 32 bits:
# Numba widens uint32 arithmetic, so every product is masked explicitly.
_M32 = np.uint64(0xFFFFFFFF)
_INIT_A = np.uint64(0x43B0D7E5)
_MULT_A = np.uint64(0x931E8875)
_INIT_B = np.uint64(0x8B51F9DD)
_MULT_B = np.uint64(0x58F38DED)
_MIX_MULT_L = np.uint64(0xCA01F9DD)
_MIX_MULT_R = np.uint64(0x4973F715)
_XSHIFT = np.uint64(16)
_POOL = 4

# PCG64 (numpy/random/src/pcg64): 128-bit LCG with the XSL-RR output, as (high, low) words.
_MUL_HI = np.uint64(2549297995355413924)
_MUL_LO = np.uint64(4865540595714422341)
_ONE = np.uint64(1)
_ZERO = np.uint64(0)

_MASK52 = np.uint64(0x000FFFFFFFFFFFFF)
_ZIG_R = 3.6541528853610087963519472518
_ZIG_INV_R = 0.27366123732975827203338247596
_KI = ki_double.astype(np.uint64)
_WI = wi_double.copy()
_FI = fi_double.copy()


def seed_words(value: int) -> np.ndarray:
    """The 32-bit words of a non-negative integer, least significant first (SeedSequence's)."""
    words = []
    while value:
        words.append(value & 0xFFFFFFFF)
        value >>= 32
    return np.array(words or [0], dtype=np.uint64)


@njit(cache=True, nogil=True)
def _hashmix(value, hash_const):
    value = (value ^ hash_const[0]) & _M32
    hash_const[0] = (hash_const[0] * _MULT_A) & _M32
    value = (value * hash_const[0]) & _M32
    return value ^ (value >> _XSHIFT)


@njit(cache=True, nogil=True)
def _mix(x, y):
    result = ((_MIX_MULT_L * x) - (_MIX_MULT_R * y)) & _M32
    return result ^ (result >> _XSHIFT)


@njit(cache=True, nogil=True)
def _words_of(value, out, at):
    """Write the 32-bit words of ``value`` (a uint64) at ``out[at:]``; return the new end."""
    out[at] = value & _M32
    at += 1
    value >>= np.uint64(32)
    while value:
        out[at] = value & _M32
        at += 1
        value >>= np.uint64(32)
    return at


@intrinsic
def _mulhi(typingctx, a, b):
    """High 64 bits of the 128-bit product of two uint64 (one ``mul`` instruction)."""
    if a != types.uint64 or b != types.uint64:
        return None

    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        return builder.trunc(builder.lshr(product, ir.Constant(wide, 64)), ir.IntType(64))

    return types.uint64(types.uint64, types.uint64), codegen


@njit(cache=True, nogil=True, inline="always")
def _pcg_step(st):
    """state = state * multiplier + inc (mod 2^128); st = [state_hi, state_lo, inc_hi, inc_lo]."""
    hi, lo = st[0], st[1]
    p_lo = lo * _MUL_LO
    p_hi = _mulhi(lo, _MUL_LO) + hi * _MUL_LO + lo * _MUL_HI
    new_lo = p_lo + st[3]
    carry = _ONE if new_lo < p_lo else _ZERO
    st[0] = p_hi + st[2] + carry
    st[1] = new_lo


@njit(cache=True, nogil=True, inline="always")
def _next_uint64(st):
    _pcg_step(st)
    return _xsl_rr(st[0], st[1])


@njit(cache=True, nogil=True, inline="always")
def _xsl_rr(hi, lo):
    """PCG64's output of the state (hi, lo): XSL-RR."""
    x = hi ^ lo
    rot = hi >> np.uint64(58)
    return (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))


@njit(cache=True, nogil=True, inline="always")
def _next_double(st):
    return np.float64(_next_uint64(st) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True, inline="always")
def _standard_normal(st):
    """NumPy's ziggurat (random_standard_normal in distributions.c), draw for draw: its
    common case (99% of draws) here, the rest in :func:`_ziggurat`."""
    r = _next_uint64(st)
    x, accepted = _ziggurat_common(r)
    return x if accepted else _ziggurat(st, r)


@njit(cache=True, nogil=True, inline="always")
def _ziggurat_common(r):
    """The ziggurat's candidate from output ``r`` and whether its common case takes it."""
    idx = r & np.uint64(0xFF)
    rabs = (r >> np.uint64(9)) & _MASK52
    x = np.float64(rabs) * _WI[idx]
    return (-x if (r >> np.uint64(8)) & _ONE else x), rabs < _KI[idx]


@njit(cache=True, nogil=True)
def _ziggurat(st, r):
    """The ziggurat of :func:`_standard_normal` from its first output ``r`` of ``st`` on."""
    while True:
        idx = np.intp(r & np.uint64(0xFF))
        r >>= np.uint64(8)
        sign = r & _ONE
        rabs = (r >> _ONE) & np.uint64(0x000FFFFFFFFFFFFF)
        x = np.float64(rabs) * _WI[idx]
        if sign:
            x = -x
        if rabs < _KI[idx]:
            return x
        if idx == 0:
            while True:
                xx = -_ZIG_INV_R * np.log1p(-_next_double(st))
                yy = -np.log1p(-_next_double(st))
                if yy + yy > xx * xx:
                    if (rabs >> np.uint64(8)) & _ONE:
                        return -(_ZIG_R + xx)
                    return _ZIG_R + xx
        elif (_FI[idx - 1] - _FI[idx]) * _next_double(st) + _FI[idx] < np.exp(-0.5 * x * x):
            return x
        r = _next_uint64(st)


# The 64 x 64 -> 128-bit product's high word in 32-bit halves, which vectorise (one
# multiplier half of _MUL_LO each): numba's 128-bit multiply does not.
_S32 = np.uint64(32)
_LO_0 = np.uint64(int(_MUL_LO) & 0xFFFFFFFF)
_LO_1 = np.uint64(int(_MUL_LO) >> 32)


@njit(cache=True, nogil=True)
def _seed_state(seed, index, stream, st):
    """PCG64(SeedSequence(seed, spawn_key=(index, stream))) into ``st``."""
    entropy = np.zeros(_POOL + seed.shape[0] + 6, dtype=np.uint64)
    n = 0
    for i in range(seed.shape[0]):
        entropy[n] = seed[i]
        n += 1
    # a spawn key pads the run entropy to the pool size before it is appended
    n = max(n, _POOL)
    n = _words_of(np.uint64(index), entropy, n)
    n = _words_of(np.uint64(stream), entropy, n)
    hash_const = np.array([_INIT_A])
    pool = np.empty(_POOL, dtype=np.uint64)
    for i in range(_POOL):
        pool[i] = _hashmix(entropy[i] if i < n else _ZERO, hash_const)
    for i_src in range(_POOL):
        for i_dst in range(_POOL):
            if i_src != i_dst:
                pool[i_dst] = _mix(pool[i_dst], _hashmix(pool[i_src], hash_const))
    for i_src in range(_POOL, n):
        for i_dst in range(_POOL):
            pool[i_dst] = _mix(pool[i_dst], _hashmix(entropy[i_src], hash_const))
    # generate_state(4, uint64): eight 32-bit words, paired little-endian
    h = _INIT_B
    words = np.empty(8, dtype=np.uint64)
    for i in range(8):
        v = (pool[i % _POOL] ^ h) & _M32
        h = (h * _MULT_B) & _M32
        v = (v * h) & _M32
        words[i] = v ^ (v >> _XSHIFT)
    init_hi = words[0] | (words[1] << np.uint64(32))
    init_lo = words[2] | (words[3] << np.uint64(32))
    seq_hi = words[4] | (words[5] << np.uint64(32))
    seq_lo = words[6] | (words[7] << np.uint64(32))
    # pcg_setseq_128_srandom_r
    st[0] = _ZERO
    st[1] = _ZERO
    st[2] = (seq_hi << _ONE) | (seq_lo >> np.uint64(63))
    st[3] = (seq_lo << _ONE) | _ONE
    _pcg_step(st)
    lo = st[1] + init_lo
    carry = _ONE if lo < init_lo else _ZERO
    st[0] = st[0] + init_hi + carry
    st[1] = lo
    _pcg_step(st)


@njit(cache=True, nogil=True)
def stream_states(seed, indices, stream):
    """PCG64 states ``[state_hi, state_lo, inc_hi, inc_lo]`` of cars ``indices``, (n, 4)."""
    out = np.empty((indices.shape[0], 4), dtype=np.uint64)
    for b in range(indices.shape[0]):
        _seed_state(seed, indices[b], stream, out[b])
    return out


@njit(cache=True, nogil=True)
def uniforms(seed, indices, stream, per_car):
    """``Generator.random(per_car)`` of each car's stream, shape (n, per_car)."""
    out = np.empty((indices.shape[0], per_car))
    st = np.empty(4, dtype=np.uint64)
    for b in range(indices.shape[0]):
        _seed_state(seed, indices[b], stream, st)
        for i in range(per_car):
            out[b, i] = _next_double(st)
    return out


# alike by design: numba compiles one loop per distribution, with no branch in the draw
@njit(cache=True, nogil=True)
def normals(seed, indices, stream, per_car):
    """``Generator.standard_normal(per_car)`` of each car's stream, shape (n, per_car)."""
    out = np.empty((indices.shape[0], per_car))
    st = np.empty(4, dtype=np.uint64)
    for b in range(indices.shape[0]):
        _seed_state(seed, indices[b], stream, st)
        for i in range(per_car):
            out[b, i] = _standard_normal(st)
    return out


#: ``sources`` of an input that is the deterministic road's ``w[k]``, or always zero.
DETERMINISTIC, ZERO = -1, -2


@njit(cache=True, nogil=True, inline="always")
def _draw_block(st, sources, w, k0, nk, buf, nl):
    """Inputs ``d[k]`` of steps k0 .. k0+nk of lanes 0 .. nl, input j from ``sources[j]``.

    A source >= 0 is a slot of each lane's streams (``st``, (lanes, slots, 4)): a stream's
    inputs draw in input order, step by step, so a loop that adds inputs on another
    stream leaves the numbers of the others as they are. :data:`DETERMINISTIC` is
    ``w[k]``, :data:`ZERO` an input that is off (a noise-free sensor). The lanes draw one
    after the other for each input: their streams are independent, so the processor
    overlaps their chains of state updates, where one lane's draws wait each for the last.
    """
    for k in range(nk):
        for j in range(sources.shape[0]):
            src = sources[j]
            if src >= 0:
                for lane in range(nl):
                    buf[k, j, lane] = _standard_normal(st[lane, src])
            elif src == DETERMINISTIC:
                for lane in range(nl):
                    buf[k, j, lane] = w[k0 + k]
            else:
                for lane in range(nl):
                    buf[k, j, lane] = 0.0


@njit(cache=True, nogil=True, inline="always")
def _draw_lanes(sv, sources, w, k0, nk, buf, nl):
    """:func:`_draw_block` of a full group, its states ``sv`` (slots, 4, 32) lane
    innermost, so that the state updates and the ziggurat's common case (99% of draws)
    are vector instructions (the state update is :func:`_pcg_step`'s with the high word
    of the product in 32-bit halves); a lane whose first output is rejected finishes on
    its own (:func:`_ziggurat`). Every lane draws the numbers of :func:`_standard_normal`,
    in the same order; a lane of zero state (past the batch) draws zeros, and lanes
    past the batch keep zero inputs.

    One function with its loops inside: a draw written as a function of its own, called
    for each input and step with a view of ``buf``, cost four counted references (atomic
    adds) on the way in and four on the way out of every draw; they were 7 % of the full
    car's kernel time (sampled, 2026-12-25). Inlined, so that it compiles with the
    kernel, under the SLP vectoriser (:func:`_slp_vectorised`): as a function of its own,
    a first compile outside it (a test calling it directly) was cached and linked into
    the kernel without vectors, which made the full car's kernel 2-3 times slower.
    """
    r = np.empty(LANES, dtype=np.uint64)
    tmp = np.empty(4, dtype=np.uint64)
    for k in range(nk):
        for j in range(sources.shape[0]):
            src = sources[j]
            if src >= 0:
                bad = 0
                for lane in range(LANES):
                    hi = sv[src, 0, lane]
                    lo = sv[src, 1, lane]
                    # state = state * multiplier + inc (mod 2^128), as _pcg_step
                    a0 = lo & _M32
                    a1 = lo >> _S32
                    t = a0 * _LO_0
                    u = a1 * _LO_0 + (t >> _S32)
                    v = a0 * _LO_1 + (u & _M32)
                    p_lo = lo * _MUL_LO
                    p_hi = (a1 * _LO_1 + (u >> _S32) + (v >> _S32) + hi * _MUL_LO
                            + lo * _MUL_HI)
                    n_lo = p_lo + sv[src, 3, lane]
                    n_hi = p_hi + sv[src, 2, lane] + (_ONE if n_lo < p_lo else _ZERO)
                    sv[src, 0, lane] = n_hi
                    sv[src, 1, lane] = n_lo
                    q = _xsl_rr(n_hi, n_lo)
                    r[lane] = q
                    y, accepted = _ziggurat_common(q)
                    buf[k, j, lane] = y
                    bad += not accepted
                if bad:
                    for lane in range(LANES):
                        q = r[lane]
                        if not _ziggurat_common(q)[1]:
                            for i in range(4):
                                tmp[i] = sv[src, i, lane]
                            buf[k, j, lane] = _ziggurat(tmp, q)
                            for i in range(4):
                                sv[src, i, lane] = tmp[i]
            elif src == DETERMINISTIC:
                for lane in range(nl):
                    buf[k, j, lane] = w[k0 + k]


@njit(cache=True, nogil=True, inline="always")
def _group(F, G, H, J, seed, first, b0, width, streams, random_road, road_state, zr0,
           road_std, x0):
    """Cars b0 .. b0+width side by side, the car innermost.

    Returns the number of real lanes, ``z = [xi; d]`` (ns+nd, width) at the initial
    state, and the PCG64 states (width, slots, 4) of each lane's streams (``streams``:
    their sub-stream numbers, the road's first). Lanes past the batch keep zero inputs
    (and zero matrices, :func:`_csr`), so they stay at rest. The initial state is at rest
    but for the road's height at state ``road_state`` (if >= 0: its stationary height,
    ``road_std`` times the road stream's first normal, or ``zr0`` on a deterministic
    road), or ``x0[b]`` when ``x0`` has rows; the road stream's first draw is made either
    way, so the road is the same.
    """
    nb, ns, _ = F.shape
    nd = G.shape[2]
    nl = min(width, nb - b0)
    z = np.zeros((ns + nd, width))
    st = np.zeros((width, streams.shape[0], 4), dtype=np.uint64)
    for lane in range(nl):
        b = b0 + lane
        index = np.uint64(first + b)
        for slot in range(streams.shape[0]):
            _seed_state(seed, index, streams[slot], st[lane, slot])
        if road_state >= 0:
            if random_road:
                z[road_state, lane] = road_std * _standard_normal(st[lane, 0])
            else:
                z[road_state, lane] = zr0
        if x0.shape[0] > 0:
            for i in range(ns):
                z[i, lane] = x0[b, i]
    return nl, z, st


@njit(cache=True, nogil=True)
def _pattern(A, B):
    """Columns of ``[A B]`` that are nonzero for some car of the batch, row by row (CSR).

    A closed loop is sparse (about half the terms of the FSLQR loop are zero); a skipped
    term is an exact zero, so the sums are the dense sums. The indices are unsigned: a
    signed index costs a test for a negative (wrap-around) index in every term.
    """
    nb, rows, na = A.shape
    ptr = np.zeros(rows + 1, dtype=np.uintp)
    idx = np.empty(rows * (na + B.shape[2]), dtype=np.uintp)
    n = 0
    for i in range(rows):
        for j in range(na + B.shape[2]):
            for b in range(nb):
                if (A[b, i, j] if j < na else B[b, i, j - na]) != 0.0:
                    idx[n] = j
                    n += 1
                    break
        ptr[i + 1] = n
    return ptr, idx[:n]


@njit(cache=True, nogil=True, inline="always")
def _rows(V, ptr, idx, z, out):
    """out = M z for the 32 lanes over the nonzero columns: ``V`` (terms, 32) holds the
    terms of ``M`` row by row in the pattern's order (:func:`_csr`), so that a step reads
    them as one stream.

    The 32 accumulators are scalars so that they stay in registers: the arrays may
    alias as far as the compiler knows, which would force a store per term. The SLP
    vectoriser (:func:`_slp_vectorised`) packs them into vector multiplies and adds:
    four registers of eight lanes, four chains of additions that overlap, where eight
    lanes made one chain per row (the full car's kernel 1.2-1.4x, the quarter car's
    1.14x faster, measured side by side 2026-12-24). Each lane's terms are summed in
    the same order whatever the width, so the numbers are those of one lane, bit for
    bit.
    """
    for i in range(ptr.shape[0] - 1):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 0.0
        a8 = a9 = a10 = a11 = a12 = a13 = a14 = a15 = 0.0
        a16 = a17 = a18 = a19 = a20 = a21 = a22 = a23 = 0.0
        a24 = a25 = a26 = a27 = a28 = a29 = a30 = a31 = 0.0
        for p in range(ptr[i], ptr[i + 1]):
            j = idx[p]
            a0 += V[p, 0] * z[j, 0]
            a1 += V[p, 1] * z[j, 1]
            a2 += V[p, 2] * z[j, 2]
            a3 += V[p, 3] * z[j, 3]
            a4 += V[p, 4] * z[j, 4]
            a5 += V[p, 5] * z[j, 5]
            a6 += V[p, 6] * z[j, 6]
            a7 += V[p, 7] * z[j, 7]
            a8 += V[p, 8] * z[j, 8]
            a9 += V[p, 9] * z[j, 9]
            a10 += V[p, 10] * z[j, 10]
            a11 += V[p, 11] * z[j, 11]
            a12 += V[p, 12] * z[j, 12]
            a13 += V[p, 13] * z[j, 13]
            a14 += V[p, 14] * z[j, 14]
            a15 += V[p, 15] * z[j, 15]
            a16 += V[p, 16] * z[j, 16]
            a17 += V[p, 17] * z[j, 17]
            a18 += V[p, 18] * z[j, 18]
            a19 += V[p, 19] * z[j, 19]
            a20 += V[p, 20] * z[j, 20]
            a21 += V[p, 21] * z[j, 21]
            a22 += V[p, 22] * z[j, 22]
            a23 += V[p, 23] * z[j, 23]
            a24 += V[p, 24] * z[j, 24]
            a25 += V[p, 25] * z[j, 25]
            a26 += V[p, 26] * z[j, 26]
            a27 += V[p, 27] * z[j, 27]
            a28 += V[p, 28] * z[j, 28]
            a29 += V[p, 29] * z[j, 29]
            a30 += V[p, 30] * z[j, 30]
            a31 += V[p, 31] * z[j, 31]
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = a0, a1, a2, a3
        out[i, 4], out[i, 5], out[i, 6], out[i, 7] = a4, a5, a6, a7
        out[i, 8], out[i, 9], out[i, 10], out[i, 11] = a8, a9, a10, a11
        out[i, 12], out[i, 13], out[i, 14], out[i, 15] = a12, a13, a14, a15
        out[i, 16], out[i, 17], out[i, 18], out[i, 19] = a16, a17, a18, a19
        out[i, 20], out[i, 21], out[i, 22], out[i, 23] = a20, a21, a22, a23
        out[i, 24], out[i, 25], out[i, 26], out[i, 27] = a24, a25, a26, a27
        out[i, 28], out[i, 29], out[i, 30], out[i, 31] = a28, a29, a30, a31


@njit(cache=True, nogil=True, inline="always")
def _rows_narrow(V, ptr, idx, z, out):
    """As :func:`_rows` for any number of lanes, each lane's terms in the same order."""
    for i in range(ptr.shape[0] - 1):
        for lane in range(V.shape[1]):
            a = 0.0
            for p in range(ptr[i], ptr[i + 1]):
                a += V[p, lane] * z[idx[p], lane]
            out[i, lane] = a


@njit(cache=True, nogil=True, inline="always")
def _csr(A, B, ptr, idx, b0, nl, width):
    """The terms of ``[A B]`` (batch, rows, ...) of cars b0 .. b0+nl in the pattern's
    order (``ptr``, ``idx``, :func:`_pattern`), (terms, width); lanes past the batch zero."""
    na = A.shape[2]
    V = np.zeros((idx.shape[0], width))
    for lane in range(nl):
        b = b0 + lane
        for i in range(ptr.shape[0] - 1):
            for p in range(ptr[i], ptr[i + 1]):
                j = idx[p]
                V[p, lane] = A[b, i, j] if j < na else B[b, i, j - na]
    return V


# alike by design, _load and _store: one copying through views of its arrays (_store(z[ns:],
# buf[kk])) counts their references at every step, the full car 0.95-0.97x (2026-12-25)
@njit(cache=True, nogil=True, inline="always")
def _load(z, ns, buf, kk):
    """The step's inputs ``buf[kk]`` into their rows of ``z``. A full group's rows are
    copied as 32 loads and then 32 stores, which the SLP vectoriser packs into four
    vector moves each: copied lane by lane, the arrays might alias as far as the
    compiler knows, and every lane was a scalar load and store (with :func:`_store`, 3 %
    of the full car's kernel samples, 2026-12-25)."""
    if z.shape[1] == LANES:
        for j in range(buf.shape[1]):
            i = ns + j
            v0, v1, v2, v3 = buf[kk, j, 0], buf[kk, j, 1], buf[kk, j, 2], buf[kk, j, 3]
            v4, v5, v6, v7 = buf[kk, j, 4], buf[kk, j, 5], buf[kk, j, 6], buf[kk, j, 7]
            v8, v9, v10, v11 = buf[kk, j, 8], buf[kk, j, 9], buf[kk, j, 10], buf[kk, j, 11]
            v12, v13, v14, v15 = buf[kk, j, 12], buf[kk, j, 13], buf[kk, j, 14], buf[kk, j, 15]
            v16, v17, v18, v19 = buf[kk, j, 16], buf[kk, j, 17], buf[kk, j, 18], buf[kk, j, 19]
            v20, v21, v22, v23 = buf[kk, j, 20], buf[kk, j, 21], buf[kk, j, 22], buf[kk, j, 23]
            v24, v25, v26, v27 = buf[kk, j, 24], buf[kk, j, 25], buf[kk, j, 26], buf[kk, j, 27]
            v28, v29, v30, v31 = buf[kk, j, 28], buf[kk, j, 29], buf[kk, j, 30], buf[kk, j, 31]
            z[i, 0], z[i, 1], z[i, 2], z[i, 3] = v0, v1, v2, v3
            z[i, 4], z[i, 5], z[i, 6], z[i, 7] = v4, v5, v6, v7
            z[i, 8], z[i, 9], z[i, 10], z[i, 11] = v8, v9, v10, v11
            z[i, 12], z[i, 13], z[i, 14], z[i, 15] = v12, v13, v14, v15
            z[i, 16], z[i, 17], z[i, 18], z[i, 19] = v16, v17, v18, v19
            z[i, 20], z[i, 21], z[i, 22], z[i, 23] = v20, v21, v22, v23
            z[i, 24], z[i, 25], z[i, 26], z[i, 27] = v24, v25, v26, v27
            z[i, 28], z[i, 29], z[i, 30], z[i, 31] = v28, v29, v30, v31
    else:
        for j in range(buf.shape[1]):
            for lane in range(z.shape[1]):
                z[ns + j, lane] = buf[kk, j, lane]


@njit(cache=True, nogil=True, inline="always")
def _store(z, nxt):
    """The next state into ``z``, a full group's rows as :func:`_load`'s."""
    if z.shape[1] == LANES:
        for i in range(nxt.shape[0]):
            v0, v1, v2, v3 = nxt[i, 0], nxt[i, 1], nxt[i, 2], nxt[i, 3]
            v4, v5, v6, v7 = nxt[i, 4], nxt[i, 5], nxt[i, 6], nxt[i, 7]
            v8, v9, v10, v11 = nxt[i, 8], nxt[i, 9], nxt[i, 10], nxt[i, 11]
            v12, v13, v14, v15 = nxt[i, 12], nxt[i, 13], nxt[i, 14], nxt[i, 15]
            v16, v17, v18, v19 = nxt[i, 16], nxt[i, 17], nxt[i, 18], nxt[i, 19]
            v20, v21, v22, v23 = nxt[i, 20], nxt[i, 21], nxt[i, 22], nxt[i, 23]
            v24, v25, v26, v27 = nxt[i, 24], nxt[i, 25], nxt[i, 26], nxt[i, 27]
            v28, v29, v30, v31 = nxt[i, 28], nxt[i, 29], nxt[i, 30], nxt[i, 31]
            z[i, 0], z[i, 1], z[i, 2], z[i, 3] = v0, v1, v2, v3
            z[i, 4], z[i, 5], z[i, 6], z[i, 7] = v4, v5, v6, v7
            z[i, 8], z[i, 9], z[i, 10], z[i, 11] = v8, v9, v10, v11
            z[i, 12], z[i, 13], z[i, 14], z[i, 15] = v12, v13, v14, v15
            z[i, 16], z[i, 17], z[i, 18], z[i, 19] = v16, v17, v18, v19
            z[i, 20], z[i, 21], z[i, 22], z[i, 23] = v20, v21, v22, v23
            z[i, 24], z[i, 25], z[i, 26], z[i, 27] = v24, v25, v26, v27
            z[i, 28], z[i, 29], z[i, 30], z[i, 31] = v28, v29, v30, v31
    else:
        for i in range(nxt.shape[0]):
            for lane in range(z.shape[1]):
                z[i, lane] = nxt[i, lane]


@njit(cache=True, nogil=True, inline="always")
def _command(K, k_ptr, k_idx, z, lane, limit):
    """The command ``u = K z`` of one lane and its clipped value, the force actually applied.

    Without a lag ``K`` is the force row of ``N``, summed over the same columns in the same
    order, so an inactive limit leaves every number as it is without a limit.
    """
    u = 0.0
    for p in range(k_ptr[0], k_ptr[1]):
        u += K[0, k_idx[p], lane] * z[k_idx[p], lane]
    return u, min(max(u, -limit), limit)


@njit(cache=True, nogil=True, inline="always")
def _accumulate(y, sq, pk, lane):
    for i in range(y.shape[0]):
        v = y[i, lane]
        sq[i, lane] += v * v
        # a NaN never wins "a > peak": the finite flag reports it through the sum of squares
        a = abs(v)
        if a > pk[i, lane]:
            pk[i, lane] = a


@njit(cache=True, nogil=True, inline="always")
def _accumulate_lanes(y, sq, pk):
    """:func:`_accumulate` of all 32 lanes, one vector per eight lanes of an output.

    Every load comes before every store (the arrays may alias as far as the compiler
    knows), so that the vectoriser can pack them. Lanes past the batch are at rest
    (zero), so summing them changes nothing that is kept.
    """
    for i in range(y.shape[0]):
        v0, v1, v2, v3 = y[i, 0], y[i, 1], y[i, 2], y[i, 3]
        v4, v5, v6, v7 = y[i, 4], y[i, 5], y[i, 6], y[i, 7]
        v8, v9, v10, v11 = y[i, 8], y[i, 9], y[i, 10], y[i, 11]
        v12, v13, v14, v15 = y[i, 12], y[i, 13], y[i, 14], y[i, 15]
        v16, v17, v18, v19 = y[i, 16], y[i, 17], y[i, 18], y[i, 19]
        v20, v21, v22, v23 = y[i, 20], y[i, 21], y[i, 22], y[i, 23]
        v24, v25, v26, v27 = y[i, 24], y[i, 25], y[i, 26], y[i, 27]
        v28, v29, v30, v31 = y[i, 28], y[i, 29], y[i, 30], y[i, 31]
        s0, s1, s2, s3 = sq[i, 0], sq[i, 1], sq[i, 2], sq[i, 3]
        s4, s5, s6, s7 = sq[i, 4], sq[i, 5], sq[i, 6], sq[i, 7]
        s8, s9, s10, s11 = sq[i, 8], sq[i, 9], sq[i, 10], sq[i, 11]
        s12, s13, s14, s15 = sq[i, 12], sq[i, 13], sq[i, 14], sq[i, 15]
        s16, s17, s18, s19 = sq[i, 16], sq[i, 17], sq[i, 18], sq[i, 19]
        s20, s21, s22, s23 = sq[i, 20], sq[i, 21], sq[i, 22], sq[i, 23]
        s24, s25, s26, s27 = sq[i, 24], sq[i, 25], sq[i, 26], sq[i, 27]
        s28, s29, s30, s31 = sq[i, 28], sq[i, 29], sq[i, 30], sq[i, 31]
        p0, p1, p2, p3 = pk[i, 0], pk[i, 1], pk[i, 2], pk[i, 3]
        p4, p5, p6, p7 = pk[i, 4], pk[i, 5], pk[i, 6], pk[i, 7]
        p8, p9, p10, p11 = pk[i, 8], pk[i, 9], pk[i, 10], pk[i, 11]
        p12, p13, p14, p15 = pk[i, 12], pk[i, 13], pk[i, 14], pk[i, 15]
        p16, p17, p18, p19 = pk[i, 16], pk[i, 17], pk[i, 18], pk[i, 19]
        p20, p21, p22, p23 = pk[i, 20], pk[i, 21], pk[i, 22], pk[i, 23]
        p24, p25, p26, p27 = pk[i, 24], pk[i, 25], pk[i, 26], pk[i, 27]
        p28, p29, p30, p31 = pk[i, 28], pk[i, 29], pk[i, 30], pk[i, 31]
        a0, a1, a2, a3 = abs(v0), abs(v1), abs(v2), abs(v3)
        a4, a5, a6, a7 = abs(v4), abs(v5), abs(v6), abs(v7)
        a8, a9, a10, a11 = abs(v8), abs(v9), abs(v10), abs(v11)
        a12, a13, a14, a15 = abs(v12), abs(v13), abs(v14), abs(v15)
        a16, a17, a18, a19 = abs(v16), abs(v17), abs(v18), abs(v19)
        a20, a21, a22, a23 = abs(v20), abs(v21), abs(v22), abs(v23)
        a24, a25, a26, a27 = abs(v24), abs(v25), abs(v26), abs(v27)
        a28, a29, a30, a31 = abs(v28), abs(v29), abs(v30), abs(v31)
        sq[i, 0], sq[i, 1] = s0 + v0 * v0, s1 + v1 * v1
        sq[i, 2], sq[i, 3] = s2 + v2 * v2, s3 + v3 * v3
        sq[i, 4], sq[i, 5] = s4 + v4 * v4, s5 + v5 * v5
        sq[i, 6], sq[i, 7] = s6 + v6 * v6, s7 + v7 * v7
        sq[i, 8], sq[i, 9] = s8 + v8 * v8, s9 + v9 * v9
        sq[i, 10], sq[i, 11] = s10 + v10 * v10, s11 + v11 * v11
        sq[i, 12], sq[i, 13] = s12 + v12 * v12, s13 + v13 * v13
        sq[i, 14], sq[i, 15] = s14 + v14 * v14, s15 + v15 * v15
        sq[i, 16], sq[i, 17] = s16 + v16 * v16, s17 + v17 * v17
        sq[i, 18], sq[i, 19] = s18 + v18 * v18, s19 + v19 * v19
        sq[i, 20], sq[i, 21] = s20 + v20 * v20, s21 + v21 * v21
        sq[i, 22], sq[i, 23] = s22 + v22 * v22, s23 + v23 * v23
        sq[i, 24], sq[i, 25] = s24 + v24 * v24, s25 + v25 * v25
        sq[i, 26], sq[i, 27] = s26 + v26 * v26, s27 + v27 * v27
        sq[i, 28], sq[i, 29] = s28 + v28 * v28, s29 + v29 * v29
        sq[i, 30], sq[i, 31] = s30 + v30 * v30, s31 + v31 * v31
        # a NaN never wins "a > peak" (the finite flag reports it through the sum of squares)
        pk[i, 0], pk[i, 1] = a0 if a0 > p0 else p0, a1 if a1 > p1 else p1
        pk[i, 2], pk[i, 3] = a2 if a2 > p2 else p2, a3 if a3 > p3 else p3
        pk[i, 4], pk[i, 5] = a4 if a4 > p4 else p4, a5 if a5 > p5 else p5
        pk[i, 6], pk[i, 7] = a6 if a6 > p6 else p6, a7 if a7 > p7 else p7
        pk[i, 8], pk[i, 9] = a8 if a8 > p8 else p8, a9 if a9 > p9 else p9
        pk[i, 10], pk[i, 11] = a10 if a10 > p10 else p10, a11 if a11 > p11 else p11
        pk[i, 12], pk[i, 13] = a12 if a12 > p12 else p12, a13 if a13 > p13 else p13
        pk[i, 14], pk[i, 15] = a14 if a14 > p14 else p14, a15 if a15 > p15 else p15
        pk[i, 16], pk[i, 17] = a16 if a16 > p16 else p16, a17 if a17 > p17 else p17
        pk[i, 18], pk[i, 19] = a18 if a18 > p18 else p18, a19 if a19 > p19 else p19
        pk[i, 20], pk[i, 21] = a20 if a20 > p20 else p20, a21 if a21 > p21 else p21
        pk[i, 22], pk[i, 23] = a22 if a22 > p22 else p22, a23 if a23 > p23 else p23
        pk[i, 24], pk[i, 25] = a24 if a24 > p24 else p24, a25 if a25 > p25 else p25
        pk[i, 26], pk[i, 27] = a26 if a26 > p26 else p26, a27 if a27 > p27 else p27
        pk[i, 28], pk[i, 29] = a28 if a28 > p28 else p28, a29 if a29 > p29 else p29
        pk[i, 30], pk[i, 31] = a30 if a30 > p30 else p30, a31 if a31 > p31 else p31


# alike by design: each function unrolls its lanes into scalars for the SLP vectoriser
@njit(cache=True, nogil=True, inline="always")
def _outer_lanes(held, n, pi, pj, acc):
    """``acc[p] += s[pi[p]] * s[pj[p]]`` for the 32 lanes, pair by pair (i <= j), over the
    ``n`` steps of ``held`` (:data:`HELD_STEPS`, m, 32) in their order.

    The sum over a run of ``s_k s_k'``, from which every output's exact inter-sample
    mean square follows (``simulation``). A pair's sums stay in registers over the steps,
    added one step after the other as step by step (the same bits): the full car's sums
    (452 pairs x 32 lanes, 116 kB) no longer fit the first-level cache, and read and
    written at every step they were the kernel's largest part. Loads before stores, as in
    :func:`_accumulate_lanes`, so that the vectoriser packs the lanes.
    """
    for p in range(pi.shape[0]):
        i, j = pi[p], pj[p]
        c0, c1, c2, c3 = acc[p, 0], acc[p, 1], acc[p, 2], acc[p, 3]
        c4, c5, c6, c7 = acc[p, 4], acc[p, 5], acc[p, 6], acc[p, 7]
        c8, c9, c10, c11 = acc[p, 8], acc[p, 9], acc[p, 10], acc[p, 11]
        c12, c13, c14, c15 = acc[p, 12], acc[p, 13], acc[p, 14], acc[p, 15]
        c16, c17, c18, c19 = acc[p, 16], acc[p, 17], acc[p, 18], acc[p, 19]
        c20, c21, c22, c23 = acc[p, 20], acc[p, 21], acc[p, 22], acc[p, 23]
        c24, c25, c26, c27 = acc[p, 24], acc[p, 25], acc[p, 26], acc[p, 27]
        c28, c29, c30, c31 = acc[p, 28], acc[p, 29], acc[p, 30], acc[p, 31]
        for k in range(n):
            a0, a1, a2, a3 = held[k, i, 0], held[k, i, 1], held[k, i, 2], held[k, i, 3]
            a4, a5, a6, a7 = held[k, i, 4], held[k, i, 5], held[k, i, 6], held[k, i, 7]
            a8, a9, a10, a11 = held[k, i, 8], held[k, i, 9], held[k, i, 10], held[k, i, 11]
            a12, a13, a14, a15 = held[k, i, 12], held[k, i, 13], held[k, i, 14], held[k, i, 15]
            a16, a17, a18, a19 = held[k, i, 16], held[k, i, 17], held[k, i, 18], held[k, i, 19]
            a20, a21, a22, a23 = held[k, i, 20], held[k, i, 21], held[k, i, 22], held[k, i, 23]
            a24, a25, a26, a27 = held[k, i, 24], held[k, i, 25], held[k, i, 26], held[k, i, 27]
            a28, a29, a30, a31 = held[k, i, 28], held[k, i, 29], held[k, i, 30], held[k, i, 31]
            b0, b1, b2, b3 = held[k, j, 0], held[k, j, 1], held[k, j, 2], held[k, j, 3]
            b4, b5, b6, b7 = held[k, j, 4], held[k, j, 5], held[k, j, 6], held[k, j, 7]
            b8, b9, b10, b11 = held[k, j, 8], held[k, j, 9], held[k, j, 10], held[k, j, 11]
            b12, b13, b14, b15 = held[k, j, 12], held[k, j, 13], held[k, j, 14], held[k, j, 15]
            b16, b17, b18, b19 = held[k, j, 16], held[k, j, 17], held[k, j, 18], held[k, j, 19]
            b20, b21, b22, b23 = held[k, j, 20], held[k, j, 21], held[k, j, 22], held[k, j, 23]
            b24, b25, b26, b27 = held[k, j, 24], held[k, j, 25], held[k, j, 26], held[k, j, 27]
            b28, b29, b30, b31 = held[k, j, 28], held[k, j, 29], held[k, j, 30], held[k, j, 31]
            c0, c1, c2, c3 = c0 + a0 * b0, c1 + a1 * b1, c2 + a2 * b2, c3 + a3 * b3
            c4, c5, c6, c7 = c4 + a4 * b4, c5 + a5 * b5, c6 + a6 * b6, c7 + a7 * b7
            c8, c9, c10, c11 = c8 + a8 * b8, c9 + a9 * b9, c10 + a10 * b10, c11 + a11 * b11
            c12, c13, c14, c15 = c12 + a12 * b12, c13 + a13 * b13, c14 + a14 * b14, c15 + a15 * b15
            c16, c17, c18, c19 = c16 + a16 * b16, c17 + a17 * b17, c18 + a18 * b18, c19 + a19 * b19
            c20, c21, c22, c23 = c20 + a20 * b20, c21 + a21 * b21, c22 + a22 * b22, c23 + a23 * b23
            c24, c25, c26, c27 = c24 + a24 * b24, c25 + a25 * b25, c26 + a26 * b26, c27 + a27 * b27
            c28, c29, c30, c31 = c28 + a28 * b28, c29 + a29 * b29, c30 + a30 * b30, c31 + a31 * b31
        acc[p, 0], acc[p, 1], acc[p, 2], acc[p, 3] = c0, c1, c2, c3
        acc[p, 4], acc[p, 5], acc[p, 6], acc[p, 7] = c4, c5, c6, c7
        acc[p, 8], acc[p, 9], acc[p, 10], acc[p, 11] = c8, c9, c10, c11
        acc[p, 12], acc[p, 13], acc[p, 14], acc[p, 15] = c12, c13, c14, c15
        acc[p, 16], acc[p, 17], acc[p, 18], acc[p, 19] = c16, c17, c18, c19
        acc[p, 20], acc[p, 21], acc[p, 22], acc[p, 23] = c20, c21, c22, c23
        acc[p, 24], acc[p, 25], acc[p, 26], acc[p, 27] = c24, c25, c26, c27
        acc[p, 28], acc[p, 29], acc[p, 30], acc[p, 31] = c28, c29, c30, c31


@njit(cache=True, nogil=True, inline="always")
def _outer(s, pi, pj, acc, lane):
    for p in range(pi.shape[0]):
        acc[p, lane] += s[pi[p], lane] * s[pj[p], lane]


@njit(cache=True, nogil=True, inline="always")
def _saturate(K, k_ptr, k_idx, Bo, Do, Co, force_out, limit, z, nxt, y, s, nl, record,
              held):
    """Replace the linear command by the clipped one in the next state and the outputs.

    ``nxt``, ``y`` and ``s`` hold the linear ``M z``, ``N z`` and ``P z``; the force the
    car sees is the clipped command, which enters through ``Bo`` (states), ``Do``
    (outputs) and ``Co`` (the held quantities of the step, when ``s`` has rows).
    """
    for lane in range(nl):
        u, v = _command(K, k_ptr, k_idx, z, lane, limit)
        delta = v - u
        if delta != 0.0:
            for i in range(nxt.shape[0]):
                nxt[i, lane] += Bo[i, 0, lane] * delta
            if record:
                for i in range(y.shape[0]):
                    y[i, lane] += Do[i, 0, lane] * delta
                if held:
                    for i in range(s.shape[0]):
                        s[i, lane] += Co[i, 0, lane] * delta
        if record and force_out >= 0:
            y[force_out, lane] = v


@njit(cache=True, nogil=True, inline="always")
def _lanes_of(A, b0, nl, width):
    """``A[b0:b0+nl]`` (nb, r, c) as (r, c, width), lanes past the batch zero."""
    out = np.zeros((A.shape[1], A.shape[2], width))
    for lane in range(nl):
        for i in range(A.shape[1]):
            for j in range(A.shape[2]):
                out[i, j, lane] = A[b0 + lane, i, j]
    return out


@njit(cache=True, nogil=True, inline="always")
def _finish(sq, pk, q4, so, b0, nl, sumsq, peak, sum4, sumouter, finite):
    for lane in range(nl):
        for p in range(so.shape[0]):
            sumouter[b0 + lane, p] = so[p, lane]
        ok = np.isfinite(q4[lane])
        if sum4.shape[0] > 0:
            sum4[b0 + lane] = q4[lane]
        for i in range(sq.shape[0]):
            sumsq[b0 + lane, i] = sq[i, lane]
            peak[b0 + lane, i] = pk[i, lane]
            # an overflow to inf or a NaN anywhere ends in the sum of squares
            if not (np.isfinite(sq[i, lane]) and np.isfinite(pk[i, lane])):
                ok = False
        finite[b0 + lane] = ok


@njit(cache=True, nogil=True, inline="always")
def _ring_of(ring0, b0, nl, width):
    """The delay lines' history (chains, R, width) of lanes b0 .. b0+nl from ``ring0``
    (n, chains, R); none when the loop has no delay line."""
    c, r = ring0.shape[1], ring0.shape[2]
    ring = np.zeros((c, max(r, 1), width))
    for lane in range(nl if c > 0 else 0):
        for t in range(c):
            for i in range(r):
                ring[t, i, lane] = ring0[b0 + lane, t, i]
    return ring


@njit(cache=True, nogil=True)
def _taps(z, ring, mask, k, heads, tap_state, tap_chain, tap_lag):
    """Keep a delay line as a ring buffer instead of a chain of shift states.

    A chain ``c_0, c_1, ..., c_L`` with ``c_j[k+1] = c_{j-1}[k]`` holds ``c_j[k] =
    c_0[k - j]``: step ``k`` stores its head ``c_0[k]`` (state ``heads[t]``) at ``k mod
    R`` and sets each tap state (``tap_state``, the links that some row reads) to the
    head ``tap_lag`` steps ago. The taps are exact copies, so every sum is the dense
    loop's, term for term.
    """
    for t in range(heads.shape[0]):
        at = k & mask
        for lane in range(z.shape[1]):
            ring[t, at, lane] = z[heads[t], lane]
    for p in range(tap_state.shape[0]):
        at = (k - tap_lag[p]) & mask
        for lane in range(z.shape[1]):
            z[tap_state[p], lane] = ring[tap_chain[p], at, lane]


@njit(cache=True, nogil=True)
def _stage(S, ptr, idx, z, v):
    """The staged quantities ``v = S z`` of a step (a whole car's road under its wheels,
    its law's samples and forces, its body's accelerations), row by row before the rows
    that read them: ``v`` is the end of ``z``, so a row reads the rows staged before it.
    A call, not inlined into the step: inlined, it slowed the quarter car's loop (which
    stages nothing) by a third, as :func:`_taps` did."""
    if z.shape[1] == LANES:
        _rows(S, ptr, idx, z, v)
    else:
        _rows_narrow(S, ptr, idx, z, v)


@njit(cache=True, nogil=True)
def _run_group(F, G, H, J, seed, first, b0, width, streams, sources, random_road, road_state,
               zr0, road_std, x0, w,
               warm, T, limit, K, Bo, Do, force_out, fourth, m_ptr, m_idx, n_ptr, n_idx, k_ptr,
               k_idx, P, Co, p_ptr, p_idx, pi, pj, out, sumsq, peak, sum4, sumouter, finite,
               S, s_ptr, s_idx, heads, tap_state, tap_chain, tap_lag, ring0):
    """Cars b0 .. b0+width of the batch, side by side (see :func:`run_lanes`)."""
    ns = F.shape[1]
    ny = H.shape[1]
    keep = out.shape[0] > 0
    saturating = limit < np.inf
    nl, z, st = _group(F, G, H, J, seed, first, b0, width, streams, random_road,
                       road_state, zr0, road_std, x0)
    M = _csr(F, G, m_ptr, m_idx, b0, nl, width)
    N = _csr(H, J, n_ptr, n_idx, b0, nl, width)
    held = pi.shape[0] > 0
    if saturating:
        Kl = _lanes_of(K, b0, nl, width)
        Bl = _lanes_of(Bo, b0, nl, width)
        Dl = _lanes_of(Do, b0, nl, width)
        Cl = _lanes_of(Co, b0, nl, width)
    else:
        Kl = Bl = Dl = Cl = np.zeros((1, 1, width))
    Pl = _csr(P, P[:, :, :0], p_ptr, p_idx, b0, nl, width)
    # the staged quantities (the forces): z = [xi; d; v], v = S [xi; d] before the rest
    nv = S.shape[1]
    Sl = _csr(S, S[:, :, :0], s_ptr, s_idx, b0, nl, width)
    v = z[z.shape[0] - nv:]
    nxt = np.empty((ns, width))
    y = np.empty((ny, width))
    held_steps = np.empty((HELD_STEPS, P.shape[1], width))
    n_held = 0
    so = np.zeros((pi.shape[0], width))
    buf = np.zeros((BLOCK, sources.shape[0], width))
    sq = np.zeros((ny, width))
    pk = np.zeros((ny, width))
    q4 = np.zeros(width)
    ring = _ring_of(ring0, b0, nl, width)
    mask = ring.shape[1] - 1
    # a full group's streams lane innermost, for the vector draws (_draw_lanes)
    sv = np.zeros((st.shape[1], 4, width if width == LANES else 0), dtype=np.uint64)
    for lane in range(nl if width == LANES else 0):
        for slot in range(st.shape[1]):
            for i in range(4):
                sv[slot, i, lane] = st[lane, slot, i]
    for k0 in range(0, warm + T, BLOCK):
        nk = min(BLOCK, warm + T - k0)
        if width == LANES:
            _draw_lanes(sv, sources, w, k0, nk, buf, nl)
        else:
            _draw_block(st, sources, w, k0, nk, buf, nl)
        for kk in range(nk):
            k = k0 + kk
            _load(z, ns, buf, kk)
            if heads.shape[0] > 0:
                _taps(z, ring, mask, k, heads, tap_state, tap_chain, tap_lag)
            if nv > 0:
                _stage(Sl, s_ptr, s_idx, z, v)
            record = k >= warm
            s = held_steps[n_held]
            # a full group takes the register-blocked loop, a narrow one the plain loop
            if width == LANES:
                if record:
                    _rows(N, n_ptr, n_idx, z, y)
                    if held:
                        _rows(Pl, p_ptr, p_idx, z, s)
                _rows(M, m_ptr, m_idx, z, nxt)
            else:
                if record:
                    _rows_narrow(N, n_ptr, n_idx, z, y)
                    if held:
                        _rows_narrow(Pl, p_ptr, p_idx, z, s)
                _rows_narrow(M, m_ptr, m_idx, z, nxt)
            if saturating:
                _saturate(Kl, k_ptr, k_idx, Bl, Dl, Cl, force_out, limit, z, nxt, y, s, nl,
                          record, held)
            if record:
                if width == LANES:
                    _accumulate_lanes(y, sq, pk)
                    if held:
                        n_held += 1
                        if n_held == HELD_STEPS:
                            _outer_lanes(held_steps, n_held, pi, pj, so)
                            n_held = 0
                else:
                    for lane in range(nl):
                        _accumulate(y, sq, pk, lane)
                        if held:
                            _outer(s, pi, pj, so, lane)
                if fourth >= 0:
                    for lane in range(nl):
                        v2 = y[fourth, lane] * y[fourth, lane]
                        q4[lane] += v2 * v2
                if keep:
                    for lane in range(nl):
                        for i in range(ny):
                            out[b0 + lane, i, k - warm] = y[i, lane]
            _store(z, nxt)
    if n_held > 0:
        _outer_lanes(held_steps, n_held, pi, pj, so)
    _finish(sq, pk, q4, so, b0, nl, sumsq, peak, sum4, sumouter, finite)


@njit(cache=True, nogil=True)
def _pairs(m, count):
    """Rows and columns of the upper triangle of an (m, m) matrix, column by column (so a
    leading block's pairs come first); none when ``count`` is 0 (the inter-sample sums
    are off)."""
    n = m * (m + 1) // 2 if count > 0 else 0
    pi = np.empty(n, dtype=np.uintp)
    pj = np.empty(n, dtype=np.uintp)
    p = 0
    for j in range(m if n else 0):
        for i in range(j + 1):
            pi[p] = i
            pj[p] = j
            p += 1
    return pi, pj


@njit(cache=True, nogil=True)
def _pair_list(pairs, m, count):
    """The pairs the kernel sums: ``pairs`` (2, p) when it has columns, else the whole
    upper triangle (:func:`_pairs`)."""
    if pairs.shape[1] > 0 and count > 0:
        return pairs[0].copy(), pairs[1].copy()
    return _pairs(m, count)


_SLP_LOCK = threading.Lock()

# What to call once before the kernels compile (not when they load from the disk cache).
# The numerics do no I/O: a face that has a terminal sets it (set_compile_notice).
_COMPILE_NOTICE = {"call": None, "given": False}


def set_compile_notice(notice) -> None:
    """Call ``notice()`` (no arguments) once, just before the first kernel compiles.

    A fresh install compiles for 20-50 s on its first simulation; the command line says so
    on stderr, at the moment it happens, so a refused input never gets the notice.
    ``None`` removes it.
    """
    _COMPILE_NOTICE["call"] = notice
    _COMPILE_NOTICE["given"] = False


def _notice_compile() -> None:
    notice = _COMPILE_NOTICE["call"]
    if notice is not None and not _COMPILE_NOTICE["given"] and not compiled_on_disk():
        _COMPILE_NOTICE["given"] = True
        notice()


#: No delay line: the kernel's last five arguments (heads, tap_state, tap_chain, tap_lag,
#: ring0) when a loop keeps every state as a state.
_NO_DELAY = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
             np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, 0, 0)))
#: No staged quantities: the kernel's ``S`` when every row reads ``[xi; d]`` only.
_NO_STAGE = np.zeros((0, 0, 0))
#: The whole triangle of ``sum s_k s_k'``: the kernel's ``pairs`` when none are given.
_NO_PAIRS = np.zeros((2, 0), dtype=np.uintp)


def compiled_for(kernel, args) -> bool:
    """Whether the Numba dispatcher ``kernel`` has machine code for the types of ``args``
    (compiled or loaded from the disk cache in this process)."""
    if not kernel.overloads:
        return False
    return tuple(kernel.typeof_pyval(a) for a in args) in kernel.overloads


def _fingerprints(args) -> tuple | None:
    """The arguments' types as Numba's dispatcher tells them apart (dtype, dimensions,
    layout, writability), in a fraction of a microsecond each: ``typeof`` took 26 us an
    argument, 1 ms a call of the kernel's 37 (2026-12-25). None (ask ``typeof``) when
    numba has no such function, or for an integer outside int64, whose type is its
    value's."""
    if _compute_fingerprint is None:
        return None
    for a in args:
        if type(a) is int and not -2**63 <= a < 2**63:
            return None
    return tuple(_compute_fingerprint(a) for a in args)


def _slp_vectorised(kernel):
    """``kernel`` compiled (or loaded from the cache) with LLVM's SLP vectoriser on.

    Numba leaves the SLP vectoriser off (``NUMBA_SLP_VECTORIZE=0``); it is what packs the
    lanes' multiply-adds into vector instructions. The switch is read when a function
    is compiled, so it is turned on, under a lock, only for the call that compiles. The
    vectoriser does not reorder floating-point arithmetic (``fastmath`` stays off), so the
    numbers are those of the scalar code, bit for bit.

    Each signature is its own compile: a call whose argument types have no machine code
    yet (a whole car after a quarter car, a read-only array where a writable one was)
    goes through the switch too. (Until 2026-12-25 only the first call did, and a second
    signature compiled without vectors and was cached so: a fresh clone's benchmark ran
    the full car at a third of its speed until the cache was cleared.)
    """

    # the argument types already seen compiled, by their fingerprints (_fingerprints)
    seen = set()

    @functools.wraps(kernel)
    def call(*args, delay=None, stage=None, pairs=None):
        args = args + (_NO_STAGE if stage is None else stage,) + (
            _NO_PAIRS if pairs is None else pairs,) + (
            _NO_DELAY if delay is None else tuple(delay))
        key = _fingerprints(args)
        if key is not None and key in seen:
            return kernel(*args)
        if compiled_for(kernel, args):
            if key is not None:
                seen.add(key)
            return kernel(*args)
        _notice_compile()
        with _SLP_LOCK:
            before = config.SLP_VECTORIZE
            config.SLP_VECTORIZE = 1
            try:
                return kernel(*args)
            finally:
                config.SLP_VECTORIZE = before

    call.kernel = kernel
    return call


@njit(cache=True, nogil=True, parallel=True)
def _run_lanes(F, G, H, J, seed, first, streams, sources, random_road, road_state, zr0,
               road_std, x0, w, warm, T, limit, K, Bo, Do, force_out, fourth, P, Co, out, sumsq, peak, sum4,
              sumouter, finite, S, pairs, heads, tap_state, tap_chain, tap_lag, ring0):
    """Simulate cars ``first ..``: sum of squares, peak |value| and a finite flag per output.

    The loop's inputs are its own count, ``nd = G.shape[2]``: input j is drawn from
    stream slot ``sources[j]`` (or is ``w[k]``, :data:`DETERMINISTIC`, or zero,
    :data:`ZERO`; :func:`_draw_block`); ``streams`` are the slots' sub-stream numbers of
    each car's seed, the road's first. ``w`` is the road input of a deterministic road
    (ignored for a random one); ``road_state`` the state of the road's height the start
    sets (-1: none). ``x0`` (n, ns) is each car's initial
    state, or has no rows for a start at rest (see :func:`_group`). Steps ``warm .. warm+T`` are recorded,
    and stored in ``out`` (n, ny, T) unless it is empty. ``limit`` < inf clips the
    command ``K [xi; d]`` (n, 1, ns+nd) at +-limit; the clipped part enters the states
    through ``Bo`` (n, ns, 1) and the outputs through ``Do`` (n, ny, 1), and output
    ``force_out`` (if >= 0) is the clipped command itself. Output ``fourth`` (if >= 0)
    also sums its fourth powers into ``sum4`` (n,), for the vibration dose value; a sum
    that overflows marks the car not finite. :data:`LANES` cars per group, each
    group one ``prange`` iteration; every lane does the same arithmetic in the same
    order, so a car's numbers do not depend on its group or its chunk.

    ``P`` (n, m, ns+nd) gives the held quantities ``s_k = P [xi_k; d_k]`` of each recorded
    step (``closedloop.Hold``; a clipped command moves them by ``Co`` (n, m, 1)), and
    ``sumouter`` (n, m (m+1) / 2) receives the sum of ``s_k s_k'`` over the recorded
    steps, its upper triangle column by column; with ``sumouter`` of no columns they are skipped
    (the at-the-samples statistics alone).

    ``stage`` (keyword of the Python wrapper: ``S`` (n, nv, ns+nd+nv)) computes ``v``
    first in each step, row by row in order, ``v_i = S_i [xi; d; v]``, each row reading
    only the ``v`` before it; every other row reads ``[xi; d; v]``: ``G`` and ``J`` (and
    ``P``) then have ``nd + nv`` columns, of which the last ``nv`` are ``v``, not drawn
    (``sources`` names the ``nd`` drawn inputs). A whole car's loop stages so
    (``bodyloop``) the road under its wheels, its law's samples, the forces computed
    from them and the body's accelerations: every row that one of them moves reads it
    once, not the terms it is made of. Without it no quantity is staged.

    ``pairs`` (keyword of the Python wrapper: (2, p) unsigned) sums only those entries
    ``(i, j)`` of ``s_k s_k'`` into ``sumouter`` (n, p) (``closedloop.Hold.pairs``: the
    entries that some output reads); without it the whole triangle.

    ``delay`` (keyword of the Python wrapper: heads, tap_state, tap_chain, tap_lag, ring0)
    runs delay lines as ring buffers (:func:`_taps`): chain ``t`` of head state
    ``heads[t]``, its history before step 0 in ``ring0`` (n, chains, R), ``R`` a power of
    two above the longest lag; ``bodysim.compact_delay`` makes them from a loop's chains of
    shift states. Without it every state is a state.
    """
    m_ptr, m_idx = _pattern(F, G)
    n_ptr, n_idx = _pattern(H, J)
    k_ptr, k_idx = _pattern(K, K[:, :, :0])
    p_ptr, p_idx = _pattern(P, P[:, :, :0])
    s_ptr, s_idx = _pattern(S, S[:, :, :0])
    pi, pj = _pair_list(pairs, P.shape[1], sumouter.shape[1])
    for g in prange((F.shape[0] + LANES - 1) // LANES):
        _run_group(F, G, H, J, seed, first, g * LANES, LANES, streams, sources, random_road,
                   road_state, zr0, road_std, x0, w, warm, T, limit, K, Bo, Do, force_out, fourth, m_ptr,
                   m_idx, n_ptr, n_idx, k_ptr, k_idx, P, Co, p_ptr, p_idx, pi, pj, out,
                   sumsq, peak, sum4, sumouter, finite, S, s_ptr, s_idx, heads, tap_state,
                   tap_chain, tap_lag, ring0)


@njit(cache=True, nogil=True)
def _run_narrow(F, G, H, J, seed, first, streams, sources, random_road, road_state, zr0,
                road_std, x0, w, warm, T, limit, K, Bo, Do, force_out, fourth, P, Co, out, sumsq, peak, sum4,
               sumouter, finite, S, pairs, heads, tap_state, tap_chain, tap_lag, ring0):
    """As :func:`run_lanes`, one car at a time on the calling thread.

    For a handful of cars, where padding to 32 lanes would do many times the
    work and waking the thread pool costs more than it gives. A car's arithmetic is that
    of its lane in :func:`run_lanes`, so the numbers are the same.
    """
    m_ptr, m_idx = _pattern(F, G)
    n_ptr, n_idx = _pattern(H, J)
    k_ptr, k_idx = _pattern(K, K[:, :, :0])
    p_ptr, p_idx = _pattern(P, P[:, :, :0])
    s_ptr, s_idx = _pattern(S, S[:, :, :0])
    pi, pj = _pair_list(pairs, P.shape[1], sumouter.shape[1])
    for b in range(F.shape[0]):
        _run_group(F, G, H, J, seed, first, b, 1, streams, sources, random_road, road_state,
                   zr0, road_std, x0, w, warm, T, limit, K, Bo, Do, force_out, fourth, m_ptr, m_idx,
                   n_ptr, n_idx, k_ptr, k_idx, P, Co, p_ptr, p_idx, pi, pj, out, sumsq,
                   peak, sum4, sumouter, finite, S, s_ptr, s_idx, heads, tap_state, tap_chain,
                   tap_lag, ring0)


run_lanes = _slp_vectorised(_run_lanes)
run_narrow = _slp_vectorised(_run_narrow)


def compiled_on_disk() -> bool:
    """Whether the simulation kernels' machine code is cached on disk for this source.

    A fresh install compiles them on first use (20-50 s), then loads them (0.2 s). The
    answer reads numba's cache index, which is not a public API: when that fails, say yes
    (the worst case is a silent compile, as without this check).
    """
    try:
        return all(bool(d._cache._cache_file._load_index()) for d in (_run_lanes, _run_narrow))
    except Exception:  # noqa: BLE001 - numba's cache layout may change between releases
        return True
