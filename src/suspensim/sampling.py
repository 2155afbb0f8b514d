"""Per-car seeded random streams and the sampled batches of a Monte Carlo."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._kernel import normals, seed_words, uniforms
from .vehicle import ParameterRanges, QuarterCar, RelativeRanges, VehicleBatch, resolve_ranges

__all__ = ["vehicle_streams", "sample_batch", "stationary_states", "stationary_draws",
           "MASS_STREAM",
           "ROAD_STREAM", "NOISE_STREAM", "START_STREAM"]

#: Sub-streams of each car's seed: its masses, its road, its sensor noise, and the
#: state it starts in (a stationary start).
MASS_STREAM, ROAD_STREAM, NOISE_STREAM, START_STREAM = 0, 1, 2, 3


def vehicle_streams(seed: int, index: int) -> tuple[np.random.Generator, ...]:
    """The three generators of car ``index``: masses, road, sensor noise.

    They depend on (seed, index) only, so a car gets the same numbers whatever the batch
    size, the chunking or the machine it runs on, and every controller meets the same
    cars, roads and noise.
    """
    return tuple(
        np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(index, j))))
        for j in (MASS_STREAM, ROAD_STREAM, NOISE_STREAM)
    )


def sample_batch(
    car: QuarterCar, ranges: ParameterRanges | RelativeRanges | None, seed: int,
    indices: Sequence[int],
) -> VehicleBatch:
    """The cars ``indices`` of a seeded Monte Carlo over ``ranges`` (None: all nominal).

    ``ranges`` as :func:`~suspensim.vehicle.resolve_ranges` reads them: relative to ``car``,
    or explicit ranges that contain its nominal masses.

    The masses are ``vehicle_streams(seed, i)[0].random(2)`` mapped onto the ranges; the
    compiled streams give exactly those numbers without building a Generator per car.
    """
    idx = np.asarray(indices, dtype=np.uint64).reshape(-1)
    u = uniforms(seed_words(seed), idx, MASS_STREAM, 2)
    return VehicleBatch.sample(car, resolve_ranges(ranges, car), u)


def stationary_states(
    covariance: np.ndarray, seed: int, indices: Sequence[int], road_state: int, road_std: float,
    *, listeners: int = 0,
) -> np.ndarray:
    """Initial states of cars ``indices`` drawn from their loops' stationary ``covariance``.

    The road's height is the one the simulator starts it at anyway, ``road_std`` times
    the first normal of the car's road stream, so the road is the same whatever the
    start; the other states are drawn given it (the Gaussian conditional) from the car's
    own start stream, and the last ``listeners`` states (filters that feed nothing
    back) last, given all the others, from the normals after theirs: a car starts in the
    same state with or without them. A car depends on (seed, index) and its covariance
    only. A car whose covariance is not finite (a loop without a stationary state)
    starts at rest.

    Parameters
    ----------
    covariance : ndarray, shape (n, ns, ns)
        Stationary covariance of each car's closed-loop state (``road_std**2`` at
        ``[road_state, road_state]``).
    road_state : int
        Index of the road's height in the state.
    listeners : int
        How many trailing states only listen.

    Returns
    -------
    ndarray, shape (n, ns)
    """
    S = np.asarray(covariance, dtype=float)
    n, ns, _ = S.shape
    idx = np.asarray(indices, dtype=np.uint64).reshape(-1)
    words = seed_words(seed)
    out = np.zeros((n, ns))
    out[:, road_state] = road_std * normals(words, idx, ROAD_STREAM, 1)[:, 0]
    ok = np.all(np.isfinite(S.reshape(n, -1)), axis=1)
    if not ok.any():
        return out
    S = S[ok]
    inner = ns - listeners
    car = np.delete(np.arange(inner), road_state)
    e = normals(words, idx[ok], START_STREAM, ns - 1)
    x = out[ok]
    x[:, car] = _conditional(S, [road_state], x[:, [road_state]], car, e[:, :len(car)])
    if listeners:
        given = np.arange(inner)
        x[:, inner:] = _conditional(S, given, x[:, given], np.arange(inner, ns),
                                    e[:, len(car):])
    out[ok] = x
    return out


def _conditional(S, given, values, drawn, e):
    """Draws of the states ``drawn`` given the states ``given`` at ``values``, per car.

    ``mean = S_dg S_gg^-1 values``, ``cov = S_dd - S_dg S_gg^-1 S_gd``, drawn as
    ``mean + L e`` with ``L`` the Cholesky factor of the covariance scaled to a
    correlation: unique, so the same on any machine. A state that never moves (zero
    variance) stays at its mean; a relative jitter of 1e-12 lets a singular covariance
    (a state fixed by the others) through.
    """
    given, drawn = np.asarray(given), np.asarray(drawn)
    Sgg = S[:, given][:, :, given]
    Sdg = S[:, drawn][:, :, given]
    # the given block can be singular too (a state fixed by the others): a pseudo-inverse
    W = Sdg @ np.linalg.pinv(Sgg, rcond=1e-12, hermitian=True) if len(given) > 1 \
        else Sdg / Sgg
    # matmul per car, not einsum: einsum's summation order depends on the batch's shape
    mean = (W @ values[:, :, None])[:, :, 0]
    C = S[:, drawn][:, :, drawn] - W @ np.swapaxes(Sdg, 1, 2)
    return mean + _correlated(C, e)


def stationary_draws(covariance: np.ndarray, seed: int, indices: Sequence[int], *,
                     road: slice | None = None) -> np.ndarray:
    """Initial states of cars ``indices``, every state drawn from the stationary
    ``covariance`` (n, ns, ns) with the car's start stream (zero mean).

    The whole car's start (:mod:`~suspensim.bodysim`), whose road states are many (a
    track each and the wheelbase delay line): drawn together, as
    :func:`stationary_states` draws the states given the road. A car whose covariance
    is not finite starts at rest.

    With ``road`` (the trailing states of the road, the same road for every car; any
    other slice draws every state together) the road is drawn first, ``r = Lr e_r`` with
    ``Lr = Srr^(1/2)`` from one eigen-decomposition for all the cars (exact also for a
    singular ``Srr``: identical tracks), and the car's states given it,
    ``z = W e_r + Lc e_z`` with ``W = Szr (Srr^+)^(1/2)`` and ``Lc = (Szz - W W')^(1/2)``:
    the same distribution at the cost of the car's block per car instead of a Cholesky
    factor of the whole loop. The roots are the symmetric ones, ``V sqrt(L) V'``, which
    are continuous in the covariance: a factor ``V sqrt(L)`` turns with the eigenvectors
    wherever eigenvalues repeat (sensors with the same noise, a car symmetric left to
    right), so that a change of the loop by rounding alone (a BLAS build, an equivalent
    formula) drew another sample, up to 6 % of one car's RMS over 0.5 s (2026-12-25);
    with the symmetric roots it moves the draw by about the square root of the rounding.
    Drawn together, some states of a whole car's loop are exact functions of the others
    (under a state law, the force held from the step before is one of the car's state and
    the road's last samples), so the correlations are then regularised by 1e-9, above
    the solver's round-off (1e-12 of the correlations): a change of 1e-9 of each variance.
    """
    S = np.asarray(covariance, dtype=float)
    n, ns, _ = S.shape
    idx = np.asarray(indices, dtype=np.uint64).reshape(-1)
    out = np.zeros((n, ns))
    ok = np.all(np.isfinite(S.reshape(n, -1)), axis=1)
    if not ok.any():
        return out
    e = normals(seed_words(seed), idx[ok], START_STREAM, ns)
    if road is None or road.stop not in (ns, None):
        out[ok] = _correlated(S[ok], e, jitter=1e-9)
        return out
    r0, factors = road.start, None
    for row, b in enumerate(np.flatnonzero(ok)):
        Srr = S[b, r0:, r0:]
        if factors is None or not np.array_equal(Srr, factors[0]):
            lam, V = np.linalg.eigh(Srr)
            keep = lam > 1e-12 * max(lam.max(), 0.0)
            Vk, root = V[:, keep], np.sqrt(lam[keep])
            # the symmetric roots Srr^(1/2) and (Srr^+)^(1/2): see the docstring
            factors = (Srr, (Vk * root) @ Vk.T, (Vk / root) @ Vk.T)
        _, Lr, Pinv = factors
        er, ez = e[row, r0:], e[row, :r0]
        W = S[b, :r0, r0:] @ Pinv
        mu, Q = np.linalg.eigh(S[b, :r0, :r0] - W @ W.T)
        # what the road fixes has no variance left: round-off, not a motion of its own
        mu[mu < 1e-12 * max(mu.max(), 0.0)] = 0.0
        out[b, r0:] = Lr @ er
        out[b, :r0] = W @ er + Q @ (np.sqrt(mu) * (Q.T @ ez))
    return out


def _correlated(C, e, jitter: float = 1e-12):
    """``L e`` per car with ``L L' = C`` (see :func:`_conditional`), the correlations
    regularised by ``jitter``."""
    var = np.clip(np.diagonal(C, axis1=1, axis2=2), 0.0, None)
    moves = var > 0.0
    scale = np.where(moves, np.sqrt(var), 0.0)
    inv = np.where(moves, 1.0 / np.where(moves, scale, 1.0), 0.0)
    R = C * inv[:, :, None] * inv[:, None, :]
    eye = np.eye(C.shape[1])
    R = np.where(moves[:, :, None] & moves[:, None, :], R, eye) + jitter * eye
    L = scale[:, :, None] * np.linalg.cholesky(R)
    return (L @ e[:, :, None])[:, :, 0]
