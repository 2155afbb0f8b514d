"""The whole closed loop (plant, road, sensors, controller) as one discrete linear system."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ._blas import one_blas_thread
from ._checks import SuspensionError, UnstableDesignError, check_time_step
from .actuator import IDEAL_ACTUATOR, Actuator
from .comfort import wk_state_space
from .law import DiscreteLaw
from .roads import RandomRoad
from .sensors import SensorNoise
from .signals import COMFORT_OUTPUTS, OUTPUTS, PERFORMANCE, STATES
from .vehicle import VehicleBatch

__all__ = [
    "ClosedLoop",
    "Hold",
    "step_mean",
    "discretise_plant",
    "closed_loop",
    "require_stable",
    "vehicle_spectral_radius",
    "continuous_poles",
    "inter_sample_mean_square",
    "append_wk",
    "hold_wk",
    "solve_stein",
    "balancing",
    "STATE_BLOCKS",
]

#: The named blocks of the closed loop's state, in order.
STATE_BLOCKS = ("plant", "road", "controller", "actuator", "noise", "filters")
#: The exogenous inputs of each step, in order: the road input (a unit normal for a
#: random road, zr' for a deterministic one), then the unit normals that drive the two
#: sensors' noise.
N_INPUTS = 3
#: The held quantities of one step, after the plant's states in :class:`Hold`'s vector:
#: road height, command, road velocity, the two sensors' noise (then any outputs
#: that are themselves held, such as the digital Wk filter's).
HELD = ("road", "command", "road_velocity", "travel_noise", "acc_noise")


@dataclass(frozen=True, eq=False)
class Hold:
    """What happens between two samples: the continuous plant under the held inputs.

    Within step k, ``s(t) = e^{M t} s_k`` for ``0 <= t < dt`` with ``s_k = P [xi_k; d_k]``,
    and every output is ``y(t) = C s(t)``. ``s = [plant states (x, and the actual force
    with a lag); then :data:`HELD`; then the held outputs]``: the plant moves under eq. 2
    with the command and the road velocity held (``zr`` moves linearly), while the
    sensor noise and a digital filter's output stay as they were sampled. At ``t = 0``,
    ``C P = [H J]`` (the samples are taken just after the force steps), except for the
    measured outputs: the ECU reads its sensors just before the force steps, so their
    sample is the sensor's signal at the end of the step before. A clipped command
    moves ``s_k`` by ``clip_input * (clip(u) - u)``. Arrays have a leading batch axis.
    """

    M: np.ndarray
    P: np.ndarray
    C: np.ndarray
    clip_input: np.ndarray
    dt: float
    #: How many leading entries of ``s`` move within a step (plant and :data:`HELD`); the
    #: rest are outputs held as they were sampled.
    moving: int = 0
    #: The states of the loop (indices of ``xi``) that are the leading entries of ``s``:
    #: the plant's, and a lag's force; they move between the samples.
    plant: tuple[int, ...] = ()

    @property
    def size(self) -> int:
        return self.M.shape[1]

    def cars(self, a: int, b: int) -> Hold:
        """The Hold of cars ``a .. b`` of the batch (each car's integrals are its own: the
        same bits alone, in a slice or in the whole batch)."""
        return dataclasses.replace(self, M=self.M[a:b], P=self.P[a:b], C=self.C[a:b],
                                   clip_input=self.clip_input[a:b])

    def pairs(self) -> np.ndarray:
        """The entries ``(i, j)``, ``i <= j``, of ``sum s_k s_k'`` that some output's mean
        square reads, (2, p) unsigned, column by column (as the kernel's full triangle).

        Output ``y = c' s`` moves within a step as ``c' e^{M t} s``, which reads only the
        entries of ``s`` that ``c`` reaches through ``M``'s pattern (the closure ``R`` of
        its nonzero columns): its mean square is a function of the block ``R x R`` of
        the sum alone, and every product with an entry outside it is an exact zero. So
        an entry that no output's block holds is never summed (on the full car's loop
        452 of the 595: no output reads the road heights under the wheels with the car's
        motion, nor a sensor's held noise with another's), and the mean
        squares are the same bits as from the full sum. The pattern is the batch's (any
        car's nonzero): a superset of a car's own, which changes no bit.
        """
        # a Monte Carlo's blocks share their pattern: the closures are found once
        return _pairs_of(*self._patterns()).copy()

    def groups(self) -> tuple:
        """:meth:`mean_squares`' groups of outputs: for each, its entries of ``s``
        (ascending), which of them are below :attr:`moving` (the integral's) and its
        outputs, as read-only arrays."""
        return _groups_of(*self._patterns(), self.moving)

    def _patterns(self) -> tuple[int, bytes, int, bytes]:
        """The batch's patterns of ``M`` (m, m) and ``C`` (ny, m) (any car's nonzero), as
        the keys of the closures' caches: sizes and the bytes of boolean arrays."""
        reads = np.any(self.M != 0.0, axis=0)
        outputs = np.any(self.C != 0.0, axis=0)
        return reads.shape[0], reads.tobytes(), outputs.shape[0], outputs.tobytes()

    def mean_covariance(self, S: np.ndarray) -> np.ndarray:
        """``(1/dt) int_0^dt C e^{M t} S e^{M' t} C' dt``, (n, ny, ny), for ``S = E[s_k s_k']``.

        The output covariance averaged over a step (Van Loan's integral, :func:`step_mean`);
        with ``S`` the sum of ``s_k s_k'`` over a run, its diagonal is each output's sum
        over the steps of its mean square within the step (the simulator's). Only the
        moving part goes through the integral (a held output's is ``S`` itself), so that
        appending a held output leaves the others' numbers as they are, bit for bit.
        """
        d = self.moving
        W = np.array(S, dtype=float)
        # a diverged car's sums are not finite: its numbers become NaN, quietly, and its
        # status says why (a warning per product would only repeat it on the terminal)
        with np.errstate(invalid="ignore", over="ignore"):
            W[:, :d, :d] = step_mean(self.M[:, :d, :d], S[:, :d, :d], self.dt)
            cov = self.C @ W @ np.swapaxes(self.C, 1, 2)
        return 0.5 * (cov + np.swapaxes(cov, 1, 2))

    def mean_squares(self, S: np.ndarray) -> np.ndarray:
        """The diagonal of :meth:`mean_covariance`, (n, ny): each output's mean square.

        Each output reads only the block of its closure (:meth:`pairs`), so the
        outputs are split in two groups that share no moving entry: those whose closures
        reach the largest set of moving entries (on a whole car, the car's motion with
        the forces, road velocities and sensors' noise), and all the others (the road
        heights under the wheels, which move with their held velocities only, and the
        held outputs); each group's block goes through :func:`step_mean` on its own.
        The full car's Hold of 34 entries (19 moving) becomes 30 (15 moving) and 12
        (4): 64 cars' mean squares 9.3 ms against 11.4 ms, the same numbers to rounding
        (each group's block is closed under ``M``: the integral on it is the whole one's
        restricted to it).
        """
        n, ny = S.shape[0], self.C.shape[1]
        out = np.zeros((n, ny))
        with np.errstate(invalid="ignore", over="ignore"):
            for entries, inner, rows in self.groups():
                # the integral on the entries below `moving` (a held output's is S itself)
                W = S[:, entries][:, :, entries]
                mv = entries[inner]
                if mv.size:
                    W[:, inner[:, None] & inner] = step_mean(
                        self.M[:, mv][:, :, mv], S[:, mv][:, :, mv], self.dt).reshape(n, -1)
                C = self.C[:, rows][:, :, entries]
                out[:, rows] = np.sum((C @ W) * C, axis=2)
        return out


def _closures(reads: np.ndarray, outputs: np.ndarray) -> np.ndarray:
    """Each output's closure (ny, m) under ``M``'s pattern ``reads`` (m, m): the entries
    of ``s`` its row ``outputs`` (ny, m) reaches."""
    out = np.array(outputs, dtype=bool)
    for o, reach in enumerate(out):
        while True:
            grown = reach | np.any(reads[reach], axis=0)
            if np.array_equal(grown, reach):
                break
            reach = grown
        out[o] = reach
    return out


@functools.lru_cache(maxsize=64)
def _groups_of(m: int, reads: bytes, ny: int, outputs: bytes, moving: int) -> tuple:
    """:meth:`Hold.mean_squares`' groups of the patterns (as :func:`_pairs_of`'s): for
    each, its entries (ascending), which of them are below ``moving`` (the integral's)
    and its outputs."""
    if ny == 0:
        return ()
    reads = np.frombuffer(reads, dtype=bool).reshape(m, m)
    reach = _closures(reads, np.frombuffer(outputs, dtype=bool).reshape(ny, m))
    moves = np.any(reads, axis=1) & (np.arange(m) < moving)
    # outputs joined through a moving entry that both reach, as components
    touch = (reach & moves) @ (reach & moves).T.astype(int) > 0
    component = np.full(ny, -1)
    for o in range(ny):
        if component[o] < 0:
            todo = [o]
            component[o] = o
            while todo:
                for p in np.flatnonzero(touch[todo.pop()] & (component < 0)):
                    component[p] = o
                    todo.append(p)
    span = {c: int(np.any(reach[component == c] & moves, axis=0).sum())
            for c in set(component.tolist())}
    main = max(span, key=lambda c: (span[c], -c))
    groups = []
    for rows in (np.flatnonzero(component == main), np.flatnonzero(component != main)):
        if rows.size:
            entries = np.flatnonzero(np.any(reach[rows], axis=0))
            group = (entries, entries < moving, rows)
            for a in group:
                a.setflags(write=False)  # cached: shared by every call with the pattern
            groups.append(group)
    return tuple(groups)


@functools.lru_cache(maxsize=64)
def _pairs_of(m: int, reads: bytes, ny: int, outputs: bytes) -> np.ndarray:
    """:meth:`Hold.pairs` of the patterns ``reads`` (m, m) of ``M`` and ``outputs`` (ny, m)
    of ``C``, each as the bytes of a boolean array."""
    reads = np.frombuffer(reads, dtype=bool).reshape(m, m)
    need = np.zeros((m, m), dtype=bool)
    for reach in _closures(reads, np.frombuffer(outputs, dtype=bool).reshape(ny, m)):
        need |= np.outer(reach, reach)
    j, i = np.nonzero(np.triu(need).T)
    return np.array([i, j], dtype=np.uintp)


def step_mean(A: np.ndarray, S: np.ndarray, dt: float) -> np.ndarray:
    """``(1/dt) int_0^dt e^{A t} S e^{A' t} dt`` for each of a batch (n, m, m).

    Van Loan's integral (C. F. Van Loan, "Computing integrals involving the matrix
    exponential", IEEE Trans. Autom. Control 23(3), 1978) by scaling and squaring: over a
    short ``h = dt / 2^j`` with ``|A| h <= 2^-8`` the integral and ``e^{A h}`` are their
    Taylor series (to 1e-18), then the interval is doubled j times,
    ``W(2h) = W(h) + e^{A h} W(h) e^{A' h}``, in which every term is bounded even for a
    stiff ``A`` (a 1e5 Hz actuator lag), where Van Loan's block exponential, which holds
    ``e^{-A h}``, would overflow. Batched small products only, no matrix exponential per
    item: cheap enough for every chunk of the simulator. Each matrix takes its own j, so
    its result does not depend on the rest of the batch.

    The rows of ``A`` that are zero (a Hold's held inputs: commands, road velocities,
    sensor noise) are held apart: with ``A = [[Am, Ah], [0, 0]]``, ``e^{A h} = [[E, G],
    [0, I]]``, and every product is on the blocks of the rows that move (``E``, ``G``),
    never on the zeros. On the full car's Hold (34 entries, 15 held) that is a third of
    the arithmetic of the whole matrices; 64 cars' integrals take 9.1 ms against 11.1 ms
    (side by side, 2026-12-25: the small products' calls, not their arithmetic, are most
    of the time), and the result is the old one's to 3e-19 of its largest entry.
    """
    n, m, _ = A.shape
    norm = np.abs(A).sum(axis=2).max(axis=1) * dt
    halvings = np.where(norm > 2.0**-8, np.ceil(np.log2(np.maximum(norm, 2.0**-8) * 2.0**8)), 0)
    # each car by its own halvings and its own rows that move, whatever the batch holds
    moves = np.any(A != 0.0, axis=2)
    keys = np.column_stack([halvings, moves])
    if n and np.all(keys == keys[0]):
        # a Monte Carlo's cars are usually of one kind (np.unique by rows takes a millisecond)
        kinds, which = keys[:1], np.zeros(n, dtype=int)
    else:
        kinds, which = np.unique(keys, axis=0, return_inverse=True)
        which = which.ravel()
    W = np.empty((n, m, m))
    for kind, (j, *moving) in enumerate(kinds):
        pick = which == kind
        moving = np.asarray(moving, dtype=bool)
        mv, hd = np.flatnonzero(moving), np.flatnonzero(~moving)
        h = dt / 2.0**j
        Ap, Sp = A[pick], S[pick]
        Am = Ap[:, mv][:, :, mv] * h
        Ah = Ap[:, mv][:, :, hd] * h
        # int_0^h e^{A t} S e^{A' t} dt = sum_k h^{k+1} / (k+1)! L^k(S), L(X) = A X + X A':
        # by blocks, L(X) = [[Y + Y', Z], [Z', 0]] with [Y Z] = [Am Ah] X's rows: only the
        # first term, S h, has a held block
        Tm, Th = Sp[:, mv][:, :, mv] * h, Sp[:, mv][:, :, hd] * h
        Wm, Wh, Whh = Tm.copy(), Th.copy(), Sp[:, hd][:, :, hd] * h
        for k in range(1, 7):
            Y = Am @ Tm + Ah @ _t(Th)
            Z = Am @ Th + Ah @ Whh if k == 1 else Am @ Th
            Tm, Th = (Y + _t(Y)) / (k + 1), Z / (k + 1)
            Wm, Wh = Wm + Tm, Wh + Th
        # e^{A h}'s rows that move, [E G], by its Taylor series
        tE, tG = Am, Ah
        E, G = np.eye(mv.size) + tE, tG
        for k in range(2, 9):
            tE, tG = tE @ Am / k, tE @ Ah / k
            E, G = E + tE, G + tG
        for _ in range(int(j)):
            Vm = E @ Wm + G @ _t(Wh)
            Vh = E @ Wh + G @ Whh
            Wm, Wh, Whh = Wm + (Vm @ _t(E) + Vh @ _t(G)), Wh + Vh, Whh + Whh
            E, G = E @ E, E @ G + G
        Wp = np.empty((Ap.shape[0], m, m))
        Wp[:, mv[:, None], mv] = Wm
        Wp[:, mv[:, None], hd] = Wh
        Wp[:, hd[:, None], mv] = _t(Wh)
        Wp[:, hd[:, None], hd] = Whh
        W[pick] = Wp
    W = W / dt
    return 0.5 * (W + _t(W))


def _t(X: np.ndarray) -> np.ndarray:
    """Each matrix of a batch transposed."""
    return np.swapaxes(X, 1, 2)


def inter_sample_mean_square(hold: Hold, outer: np.ndarray,
                             pairs: np.ndarray | None = None) -> np.ndarray:
    """Each output's sum over the steps of its mean square within the step, (n, ny).

    ``outer`` (n, m (m+1) / 2) is the kernel's sum of ``s_k s_k'``, its upper triangle
    column by column, or (n, p) its entries ``pairs`` (:meth:`Hold.pairs`; the rest,
    which no output reads, zero). The step's mean of ``y_i^2`` is linear in ``s_k s_k'``, so the sum
    over the steps is the step mean of the summed matrix,
    ``c_i' (1/dt) int_0^dt e^{M t} (sum s s') e^{M' t} dt c_i``: one integral per car
    and group of outputs (:meth:`Hold.mean_squares`), whatever the duration.
    """
    n, m = outer.shape[0], hold.size
    if pairs is None:
        col, row = np.tril_indices(m)  # (i, j) = (col, row): by j, then i <= j
    else:
        col, row = pairs
    S = np.zeros((n, m, m))
    S[:, col, row] = outer
    S[:, row, col] = outer
    return hold.mean_squares(S)


def continuous_poles(z, dt: float) -> np.ndarray:
    """Equivalent continuous-time poles ``ln(z) / dt`` of discrete poles ``z``, 1/s.

    A pole at z = 0 (a deadbeat state, infinitely fast) maps to -inf.
    """
    z = np.asarray(z)
    zero = z == 0
    s = np.log(np.where(zero, 1.0, z).astype(complex)) / dt
    return np.where(zero, -np.inf, s)


def discretise_plant(batch: VehicleBatch, dt: float):
    """Exact zero-order-hold discretisation of eq. 2 for every car of ``batch``.

    Returns Phi = e^{A dt}, Gamma_u and Gamma_w (shapes (n, 4, 4), (n, 4, 1), (n, 4, 1)),
    from one matrix exponential of the augmented matrix [[A, B, E], [0, 0, 0]] dt.
    """
    m = batch.matrices()
    n = len(batch)
    M = np.zeros((n, 6, 6))
    M[:, :4, :4] = m.A
    M[:, :4, 4:5] = m.B
    M[:, :4, 5:6] = m.E
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    return X[:, :4, :4], X[:, :4, 4:5], X[:, :4, 5:6]


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """``xi[k+1] = F xi[k] + G d[k]``, ``y[k] = H xi[k] + J d[k]`` for each car.

    ``xi = [x (4), zr, c (controller states), F (the actuator's force: a lag's state,
    or for the ideal actuator the force of the step before, which acts when the sensors
    are read), n (the two sensors' noise, when there is any), q (8 Wk filter states,
    with comfort)]``, named by ``states`` (:data:`STATE_BLOCKS`: "plant", "road",
    "controller", "actuator", "noise", "filters", each a slice of ``xi``);
    ``d`` as :data:`N_INPUTS`; ``y`` as ``outputs`` (:data:`~suspensim.signals.OUTPUTS`,
    or :data:`~suspensim.signals.COMFORT_OUTPUTS` with comfort). Arrays have a leading
    batch axis.

    The command the law sends is ``u = K [xi; d]`` (``command``, (n, 1, ns+3)). A force
    limit replaces it by ``clip(u)``, which changes the next state by
    ``command_input * (clip(u) - u)`` ((n, ns, 1)) and the outputs by
    ``command_output * (clip(u) - u)`` ((n, ny, 1)); output ``force_output`` (or none,
    -1, when the force is the lag's state) is then the clipped command itself.
    """

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    J: np.ndarray
    dt: float
    random_road: bool
    command: np.ndarray | None = None
    command_input: np.ndarray | None = None
    command_output: np.ndarray | None = None
    force_output: int = -1
    outputs: tuple[str, ...] = OUTPUTS
    states: Mapping[str, slice] = field(default_factory=dict)
    hold: Hold | None = None
    #: The same loop with quantities staged (a whole car's): its last inputs are ``v =
    #: command [xi; d]`` (the road under the wheels, the law's samples, its forces, the
    #: body's accelerations), computed first in each step, so that the rows they move
    #: read them once instead of the terms they are made of (the simulator's kernel runs
    #: it; everything else reads the loop over ``[xi; d]``). None: nothing staged.
    staged: ClosedLoop | None = None
    #: A staged loop's ``v`` as the kernel computes it, in order: row ``i`` over ``[xi;
    #: d; v]``, reading only the ``v`` before it (the forces from the law's samples, say).
    #: None: not a staged loop.
    stage: np.ndarray | None = None

    @property
    def n_states(self) -> int:
        return self.F.shape[1]

    @property
    def filter_states(self) -> int:
        """How many states only listen (the Wk filter's): they feed nothing back."""
        block = self.states.get("filters", slice(0, 0))
        return block.stop - block.start

    @property
    def car_states(self) -> np.ndarray:
        """Indices of the states that close the loop: plant, controller and actuator.

        The road's state feeds the car but is never fed back (for a deterministic road it
        is an integrator by construction), and the filters only listen, so their poles
        say nothing about whether the controller stabilises the car. Nor does the held
        force of an ideal actuator when no law reads it (LQR, passive: it only makes the
        accelerometer's sample, and feeds no state): its pole is 0, a memory, not a mode.
        """
        idx = np.concatenate([np.arange(self.n_states)[self.states[name]]
                              for name in ("plant", "controller", "actuator")])
        memory = np.all(self.F[:, :, idx] == 0.0, axis=(0, 1))
        return idx[~memory]

    def output_index(self, name: str) -> int:
        """Row of output ``name`` in ``H`` and ``J``."""
        return self.outputs.index(name)

    def car_poles(self) -> np.ndarray:
        """Discrete poles of car, controller and actuator, per car, shape (n, states)."""
        keep = self.car_states
        return np.linalg.eigvals(self.F[:, keep][:, :, keep])

    def spectral_radius(self) -> np.ndarray:
        """Largest |pole| of car, controller and actuator, per car (< 1 is stable)."""
        return np.max(np.abs(self.car_poles()), axis=-1)

    def output_covariance(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The outputs' stationary covariance from the state's ``S`` (n, ns, ns).

        Returns ``(continuous, samples)``, each (n, ny, ny): the mean over a step,
        ``(1/dt) int_0^dt C e^{M t} P Z P' e^{M' t} C' dt`` with ``Z = diag(S, I)``
        (:class:`Hold`), and at the samples, ``H S H' + J J'``. The one computation of
        both for the exact statistics and the simulator's stationary start.
        """
        n, ns = self.F.shape[0], self.n_states
        nd = self.G.shape[2]
        Z = np.zeros((n, ns + nd, ns + nd))
        Z[:, :ns, :ns] = S
        Z[:, ns:, ns:] = np.eye(nd)
        samples = self.H @ S @ np.swapaxes(self.H, 1, 2) + self.J @ np.swapaxes(self.J, 1, 2)
        hold = self.hold
        continuous = hold.mean_covariance(hold.P @ Z @ np.swapaxes(hold.P, 1, 2))
        return continuous, samples

    def stationary_covariance(self) -> np.ndarray:
        """Stationary covariance of ``xi`` per car, ``S = F S F^T + G G^T``, (n, ns, ns).

        Smith's doubling, all cars at once: ``S_{j+1} = S_j + A_j S_j A_j^T`` with
        ``A_{j+1} = A_j^2`` sums the series ``sum_k F^k G G^T F^kT`` 2^j terms at a
        time, so a pole at 1 - 1e-6 needs about 25 batched products instead of one
        Kronecker solve of size ns^2 per car. Every term is positive semi-definite, so
        the sum cannot lose its definiteness. A car whose loop has no stationary state
        (a pole on or outside the unit circle, or a deterministic road's integrator) gets
        NaN.
        """
        nf = self.filter_states
        if nf:
            # the filters only listen: the other states' covariance is that of their own
            # loop, solved alone so that it is the same, bit for bit, with or without them
            keep = slice(0, self.n_states - nf)
            inner = _doubling(self.F[:, keep, keep], self.G[:, keep])
            S = _doubling(self.F, self.G)
            S[:, keep, keep] = inner
            return S
        return _doubling(self.F, self.G)


def _doubling(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``S = F S F^T + G G^T`` per car by Smith's doubling (see
    :meth:`ClosedLoop.stationary_covariance`); NaN for a car whose series diverges."""
    A = F.copy()
    S = G @ np.swapaxes(G, 1, 2)
    todo = np.arange(len(A))
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(64):
            At = A[todo]
            step = At @ S[todo] @ np.swapaxes(At, 1, 2)
            S[todo] += step
            d = np.diagonal(S[todo], axis1=1, axis2=2)
            small = np.diagonal(step, axis1=1, axis2=2) <= 1e-17 * d
            finite = np.isfinite(d).all(axis=1)
            done = small.all(axis=1) | ~finite
            S[todo[~finite]] = np.nan
            todo = todo[~done]
            if not len(todo):
                break
            A[todo] = A[todo] @ A[todo]
    S[todo] = np.nan
    return 0.5 * (S + np.swapaxes(S, 1, 2))


def _discretise_with_lag(batch: VehicleBatch, dt: float, bandwidth_hz: float):
    """Exact ZOH discretisation of the car with the actuator lag as a fifth state.

    ``[x; Fa]' = [[A, B], [0, -w]] [x; Fa] + [0; w] u + [E; 0] zr'`` with
    ``w = 2 pi bandwidth_hz``: the car sees the lag's output, which moves within a step,
    so plant and lag are discretised together (one matrix exponential, as eq. 2 alone).
    Returns Phi (n, 5, 5), Gamma_u (n, 5, 1), Gamma_w (n, 5, 1).
    """
    m = batch.matrices()
    n = len(batch)
    omega = 2.0 * np.pi * bandwidth_hz
    M = np.zeros((n, 7, 7))
    M[:, :4, :4] = m.A
    M[:, :4, 4:5] = m.B
    M[:, 4, 4] = -omega
    M[:, 4, 5] = omega
    M[:, :4, 6:7] = m.E
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    return X[:, :5, :5], X[:, :5, 5:6], X[:, :5, 6:7]


def closed_loop(
    batch: VehicleBatch,
    law: DiscreteLaw,
    road,
    noise: SensorNoise,
    dt: float,
    actuator: Actuator = IDEAL_ACTUATOR,
    *,
    comfort: bool = False,
) -> ClosedLoop:
    """Assemble the discrete closed loop of ``law`` driving every car of ``batch``.

    ``comfort=True`` appends the digital ISO 2631-1 Wk filter
    (:func:`~suspensim.comfort.wk_state_space`) driven by the sprung-mass acceleration,
    and its output "acc_weighted" (:data:`COMFORT_OUTPUTS`); it needs dt <= 2.5 ms.

    With ``actuator.bandwidth_hz`` the law's command goes through a first-order lag; the
    "force" output is then the lag's output, the force that acts on the car, and the
    accelerometer sees that force. The sensors are read just before the force steps
    (docs/conventions.md): the accelerometer sample carries the force acting then, the
    lag's state, or for the ideal actuator the force of the step before (the state
    "actuator"), so the law's feed-through makes no algebraic loop.
    ``actuator.force_limit`` is not part of the linear loop: it is applied by the
    simulator through ``command``.
    """
    dt = check_time_step(dt)
    if not isinstance(actuator, Actuator):
        raise SuspensionError(f"actuator must be an Actuator; got {actuator!r}",
                              argument="actuator")
    if abs(law.dt - dt) > 1e-15 * dt:
        raise SuspensionError(f"the law runs at dt = {law.dt!r}, the simulation at {dt!r}",
                              argument="dt")
    n = len(batch)
    m = batch.matrices()
    lag = actuator.bandwidth_hz is not None
    nc = law.n_states
    # the sensors' noise is two states (their low-pass), absent when there is none
    nn = 2 if noise.active else 0
    # one actuator state: the lag's force, or for an ideal actuator the force applied over
    # the step before, which is what acts when the ECU reads its sensors (at kT-)
    ns = 6 + nc + nn
    states = _blocks(4, nc, 1, nn, 0)
    sx, sc, sa = states["plant"], states["controller"], states["actuator"]
    sr = states["road"].start
    # the states the car's discretisation updates: x, and the actual force with a lag
    sp = np.r_[sx, sa] if lag else sx
    # the noise on each sensor as a function of xi: the state of its low-pass
    Nz = np.zeros((n, 2, ns))
    if nn:
        Nz[:, :, states["noise"]] = np.eye(2)
    if lag:
        Phi, Gu, Gw = _discretise_with_lag(batch, dt, actuator.bandwidth_hz)
    else:
        Phi, Gu, Gw = discretise_plant(batch, dt)
    # the force acting just before the step, as a function of xi: the actuator state
    Sa = np.zeros((n, 1, ns))
    Sa[:, 0, sa] = 1.0
    # sensor outputs at kT-, just before the force steps: ys = Cs x + Ds F(kT-) + v (eq. 7
    # plus noise); they do not depend on the new command, so there is no algebraic loop
    Ys = np.zeros((n, 2, ns))
    Ys[:, :, sx] = m.Cs
    Ys = Ys + m.Ds @ Sa + Nz
    Yd = np.zeros((n, 2, N_INPUTS))
    # what the law reads
    if law.measures == "state":
        Mx = np.zeros((n, 4, ns))
        Mx[:, :, sx] = np.eye(4)
        Md = np.zeros((n, 4, N_INPUTS))
    else:
        Mx, Md = Ys, Yd
    # u = Ku xi + Kd d: the command the law sends at sample k
    Ku = law.Dc[None] @ Mx
    Ku[:, :, sc] += law.Cc[None]
    Kd = law.Dc[None] @ Md
    # the force on the car over the step: the lag's state, or the command itself
    Fu, Fd = (Sa, np.zeros((n, 1, N_INPUTS))) if lag else (Ku, Kd)

    # road: zr[k+1] = phi zr[k] + sigma e[k]; w[k] = (zr[k+1] - zr[k]) / dt
    W = np.zeros((n, 1, ns))
    Wd = np.zeros((n, 1, N_INPUTS))
    R = np.zeros((n, 1, ns))
    Rd = np.zeros((n, 1, N_INPUTS))
    if isinstance(road, RandomRoad):
        phi, sigma = road.ar1(dt)
        W[:, 0, sr] = (phi - 1.0) / dt
        Wd[:, 0, 0] = sigma / dt
        R[:, 0, sr] = phi
        Rd[:, 0, 0] = sigma
    else:
        Wd[:, 0, 0] = 1.0
        R[:, 0, sr] = 1.0
        Rd[:, 0, 0] = dt

    F = np.zeros((n, ns, ns))
    G = np.zeros((n, ns, N_INPUTS))
    Px = np.zeros((n, len(Phi[0]), ns))
    Px[:, :, sp] = Phi
    F[:, sp, :] = Px + Gu @ Ku + Gw @ W
    G[:, sp, :] = Gu @ Kd + Gw @ Wd
    F[:, sr:sr + 1, :] = R
    G[:, sr:sr + 1, :] = Rd
    if not lag:
        # the held force of the next step's sensor reading is this step's command
        F[:, sa, :] = Ku
        G[:, sa, :] = Kd
    if nn:
        # each sensor's low-pass, sampled exactly: n[k+1] = a n[k] + b e[k]
        a, b = noise.sampled(dt)
        sn = states["noise"]
        F[:, sn, sn] = a * np.eye(2)
        G[:, sn, 1:3] = np.diag(b)
    if nc:
        Cx = np.zeros((n, nc, ns))
        Cx[:, :, sc] = law.Ac
        F[:, sc, :] = Cx + law.Bc[None] @ Mx
        G[:, sc, :] = law.Bc[None] @ Md

    # output rows by name; Cr and Dr have the rows of yr (eq. 5), the state x those of STATES
    row = {k: slice(i, i + 1) for i, k in enumerate(OUTPUTS)}
    measured = slice(row["travel_measured"].start, row["acc_measured"].stop)
    yr_acc = slice(PERFORMANCE.index("acc"), PERFORMANCE.index("acc") + 1)
    travel, tyre = STATES.index("suspension_travel"), STATES.index("tyre_deflection")
    ny = len(OUTPUTS)
    H = np.zeros((n, ny, ns))
    J = np.zeros((n, ny, N_INPUTS))
    H[:, row["swsc"], travel] = 1.0 / batch.nominal.z_max
    H[:, row["dtlc"], tyre] = (batch.nominal.kt / ((batch.ms + batch.mu) * batch.nominal.g))[:, None]
    H[:, row["acc"], sx] = m.Cr[:, yr_acc, :]
    H[:, row["acc"], :] += m.Dr[:, yr_acc, :] @ Fu
    J[:, row["acc"], :] = m.Dr[:, yr_acc, :] @ Fd
    H[:, row["force"], :] = Fu
    J[:, row["force"], :] = Fd
    # what the ECU read at kT-, before the force stepped
    H[:, measured, :] = Ys
    J[:, measured, :] = Yd
    H[:, row["road_height"], sr] = 1.0

    # a force limit clips the command: where a change of the command enters (nowhere in
    # what the sensors read at kT-, so neither in the controller's next state)
    Bo = np.zeros((n, ns, 1))
    Do = np.zeros((n, ny, 1))
    Bo[:, sp, :] = Gu
    if not lag:
        # without a lag the clipped command is the force: the car and the held force see it
        Bo[:, sa, 0] = 1.0
        Do[:, row["acc"], :] = m.Dr[:, yr_acc, :]
        Do[:, row["force"], 0] = 1.0
    K = np.concatenate([Ku, Kd], axis=2)
    hold = _hold(batch, actuator, dt, states, K, np.concatenate([W, Wd], axis=2))
    if comfort:
        F, G, H, J, K, Bo, Do = append_wk(F, G, H, J, K, Bo, Do, dt, OUTPUTS.index("acc"))
        states = _blocks(4, nc, 1, nn, F.shape[1] - ns)
        hold = hold_wk(hold, H, J, Do)
    return ClosedLoop(F, G, H, J, dt, isinstance(road, RandomRoad), command=K,
                      command_input=Bo, command_output=Do,
                      force_output=-1 if lag else OUTPUTS.index("force"),
                      outputs=COMFORT_OUTPUTS if comfort else OUTPUTS, states=states,
                      hold=hold)


def _hold(batch: VehicleBatch, actuator: Actuator, dt: float, states, K, W) -> Hold:
    """The inter-sample description of the loop (:class:`Hold`), outputs :data:`OUTPUTS`.

    ``K`` (n, 1, ns+3) is the command and ``W`` (n, 1, ns+3) the road velocity of a step
    as functions of ``[xi; d]``. The sensors' noise is the state of their low-pass
    (``states["noise"]``), held over the step: a measured output is a sample.
    """
    m = batch.matrices()
    n = len(batch)
    lag = actuator.bandwidth_hz is not None
    npl = 4 + lag
    zr, cmd, vel, v1, v2 = range(npl, npl + len(HELD))
    size = npl + len(HELD)
    ns = K.shape[2] - N_INPUTS
    # eq. 2, and the lag F' = w (u - F) driven by the held command
    M = np.zeros((n, size, size))
    M[:, :4, :4] = m.A
    M[:, :4, vel] = m.E[:, :, 0]
    M[:, zr, vel] = 1.0
    if lag:
        omega = 2.0 * np.pi * actuator.bandwidth_hz
        M[:, :4, 4] = m.B[:, :, 0]
        M[:, 4, 4] = -omega
        M[:, 4, cmd] = omega
    else:
        M[:, :4, cmd] = m.B[:, :, 0]
    P = np.zeros((n, size, ns + N_INPUTS))
    plant = np.arange(ns)[states["plant"]]
    if lag:
        plant = np.r_[plant, np.arange(ns)[states["actuator"]]]
    P[:, np.arange(npl), plant] = 1.0
    P[:, zr, states["road"].start] = 1.0
    P[:, cmd, :] = K[:, 0]
    P[:, vel, :] = W[:, 0]
    sn = np.arange(ns)[states["noise"]]
    if sn.size:
        P[:, v1, sn[0]] = 1.0
        P[:, v2, sn[1]] = 1.0
    # the outputs of OUTPUTS over s, as H over xi in closed_loop
    force = 4 if lag else cmd
    row = {k: i for i, k in enumerate(OUTPUTS)}
    yr_acc = PERFORMANCE.index("acc")
    C = np.zeros((n, len(OUTPUTS), size))
    C[:, row["swsc"], STATES.index("suspension_travel")] = 1.0 / batch.nominal.z_max
    C[:, row["dtlc"], STATES.index("tyre_deflection")] = (
        batch.nominal.kt / ((batch.ms + batch.mu) * batch.nominal.g))
    C[:, row["acc"], :4] = m.Cr[:, yr_acc, :]
    C[:, row["acc"], force] += m.Dr[:, yr_acc, 0]
    C[:, row["force"], force] = 1.0
    for i, (name, noise) in enumerate((("travel_measured", v1), ("acc_measured", v2))):
        C[:, row[name], :4] = m.Cs[:, i, :]
        C[:, row[name], force] += m.Ds[:, i, 0]
        C[:, row[name], noise] = 1.0
    C[:, row["road_height"], zr] = 1.0
    clip = np.zeros((n, size, 1))
    clip[:, cmd, 0] = 1.0
    return Hold(M, P, C, clip, dt, size, tuple(int(i) for i in plant))


def hold_wk(hold: Hold, H, J, Do) -> Hold:
    """``hold`` with the digital Wk filter's output appended as a held quantity.

    ``H``, ``J``, ``Do`` are the loop's with the filter appended (:func:`append_wk`): its
    output "acc_weighted" is their last row, after the rows of ``hold.C``. The filter runs
    on the samples, so its output is what it is at the sample and stays there for the
    step (the ISO weighting of the sampled acceleration).
    """
    n, m, _ = hold.M.shape
    ny = hold.C.shape[1]
    w = ny  # the row of "acc_weighted", after the loop's other outputs
    M = np.zeros((n, m + 1, m + 1))
    M[:, :m, :m] = hold.M
    ns = hold.P.shape[2] - J.shape[2]
    # the Wk filter's states come after the loop's own, before the inputs
    P = np.zeros((n, m + 1, H.shape[2] + J.shape[2]))
    P[:, :m, :ns] = hold.P[:, :, :ns]
    P[:, :m, H.shape[2]:] = hold.P[:, :, ns:]
    P[:, m, :H.shape[2]] = H[:, w]
    P[:, m, H.shape[2]:] = J[:, w]
    C = np.zeros((n, ny + 1, m + 1))
    C[:, :ny, :m] = hold.C
    C[:, ny, m] = 1.0
    clip = np.concatenate([hold.clip_input, Do[:, w:w + 1, :]], axis=1)
    return Hold(M, P, C, clip, hold.dt, hold.moving, hold.plant)


def _blocks(plant: int, controller: int, actuator: int, noise: int,
            filters: int) -> dict[str, slice]:
    """The slices of :data:`STATE_BLOCKS` for blocks of these sizes (one road state)."""
    sizes = dict(zip(STATE_BLOCKS, (plant, 1, controller, actuator, noise, filters)))
    out, start = {}, 0
    for name in STATE_BLOCKS:
        out[name] = slice(start, start + sizes[name])
        start += sizes[name]
    return out


def solve_stein(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``X = A X A' + Q`` (the discrete Lyapunov equation), solved on ``A`` balanced by
    powers of two.

    A whole car's loop mixes metres, radians and newtons (its entries span thirteen orders
    of magnitude). On it as it is, scipy's Bartels and Stewart lost up to three digits of
    the stationary covariance: each entry over the geometric mean of its two variances
    was off by 2e-5 on the FSLQR full car, 1.4e-4 on sky-hook's and 1.8e-3 on H2's
    (measured 2026-12-25 against the Kronecker product's direct solve, which agrees with
    this to 1e-11). Balanced (``diag(1/s) A diag(s)``, Osborne's iteration without
    permutation, :func:`scipy.linalg.matrix_balance`), the same equation to the bit,
    since the scalings are powers of two, is solved to 1e-11 or better, and faster.
    """
    s = balancing(A)
    X = scipy.linalg.solve_discrete_lyapunov(A / s[:, None] * s, Q / s[:, None] / s)
    return X * s[:, None] * s


def balancing(A: np.ndarray) -> np.ndarray:
    """The powers of two ``s`` that balance ``A``: ``diag(1/s) A diag(s)`` has rows and
    columns of like norms (Osborne's iteration without permutation,
    :func:`scipy.linalg.matrix_balance`); exact scalings, for :func:`solve_stein` and the
    designs' Stein equations."""
    return scipy.linalg.matrix_balance(A, permute=False, separate=True)[1][0]


def append_wk(F, G, H, J, K, Bo, Do, dt, acc: int):
    """The loop with the Wk filter's states and output appended, driven by output ``acc``
    (the row of the body's vertical acceleration, "acc").

    ``q[k+1] = Aw q + Bw acc[k]`` and ``a_w = Cw q + Dw acc[k]`` with ``acc = H_a xi + J_a d``:
    the filter is linear, so comfort is one more block of the same linear system and the
    simulator streams its RMS and peak like any other output.
    """
    Aw, Bw, Cw, Dw = wk_state_space(dt)
    n, ns, _ = F.shape
    ny = H.shape[1]
    nq = Aw.shape[0]
    a = acc
    Ha, Ja, Da = H[:, a:a + 1, :], J[:, a:a + 1, :], Do[:, a:a + 1, :]
    F2 = np.zeros((n, ns + nq, ns + nq))
    F2[:, :ns, :ns] = F
    F2[:, ns:, :ns] = Bw[None, :, None] * Ha
    F2[:, ns:, ns:] = Aw
    G2 = np.concatenate([G, Bw[None, :, None] * Ja], axis=1)
    H2 = np.zeros((n, ny + 1, ns + nq))
    H2[:, :ny, :ns] = H
    H2[:, ny:, :ns] = Dw * Ha
    H2[:, ny, ns:] = Cw
    J2 = np.concatenate([J, Dw * Ja], axis=1)
    K2 = np.concatenate([K[:, :, :ns], np.zeros((n, K.shape[1], nq)), K[:, :, ns:]], axis=2)
    # a clipped command moves the acceleration, and so the filter, by the same amount
    Bo2 = np.concatenate([Bo, Bw[None, :, None] * Da], axis=1)
    Do2 = np.concatenate([Do, Dw * Da], axis=1)
    return F2, G2, H2, J2, K2, Bo2, Do2


def require_stable(loop: ClosedLoop, name: str, rho: np.ndarray | None = None, *,
                   simulating: bool = False, first: int = 0) -> None:
    """Refuse a closed loop that is not asymptotically stable for every car (``first``:
    the Monte Carlo index of the loop's first car, for the message).

    ``rho`` is :func:`vehicle_spectral_radius` of ``loop`` when the caller has it already.
    Only a simulation can run an unstable loop, so only with ``simulating`` does the
    message suggest ``allow_unstable`` (and name it as the argument); otherwise it names
    the controller: the exact statistics of an unstable loop do not exist.
    """
    rho = vehicle_spectral_radius(loop) if rho is None else np.asarray(rho)
    if not np.all(rho < 1.0):  # NaN counts as unstable
        worst = int(np.argmax(np.where(np.isnan(rho), np.inf, rho)))
        remedy = ("pass allow_unstable=True to simulate it anyway" if simulating else
                  "an unstable loop has no stationary statistics; change the design or the "
                  "car")
        raise UnstableDesignError(
            f"controller {name!r} does not stabilise car {first + worst}: closed-loop "
            f"spectral radius {rho[worst]:.6g} >= 1 ({remedy})",
            argument="allow_unstable" if simulating else "controller",
        )


def vehicle_spectral_radius(loop: ClosedLoop) -> np.ndarray:
    """Spectral radius of car, controller and actuator (:meth:`ClosedLoop.spectral_radius`)."""
    return loop.spectral_radius()
