"""H2-optimal sensor-only and static output-feedback laws: the paper's cost minimised directly."""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.linalg

from ..closedloop import closed_loop
from .._checks import SuspensionError, check_choice, check_int, check_positive, check_vector
from ..roads import WHITE_NOISE_INTENSITY, RandomRoad
from ..sensors import DEFAULT_NOISE, SensorNoise
from ..signals import IDEAL_SIGNALS
from ..vehicle import PAPER_VEHICLE, QuarterCar, VehicleBatch
from ..law import DiscreteLaw
from .base import Controller
from .fslqr import FSLQR, PAPER_FSLQR_WEIGHTS
from .lqr import PAPER_LQR_WEIGHTS, FullStateLQR, lqr_design
from .passive import Passive

__all__ = [
    "H2Design",
    "H2FSLQR",
    "StaticOutputFeedback",
    "LawFamily",
    "fslqr_family",
    "output_family",
    "h2_cost",
    "h2_design",
    "optimise_family",
    "DEFAULT_ROAD",
    "cached_h2",
]

#: The design road of the issue: class C at 35 km/h.
DEFAULT_ROAD = RandomRoad("C", 35.0)

Model = Literal["discrete", "continuous"]
Aggregate = Literal["mean", "max"]


@dataclass(frozen=True, eq=False)
class LawFamily:
    """Laws ``law(theta)`` whose closed loop is affine in the gains ``theta``.

    Attributes
    ----------
    name : str
        What the structure is ("fslqr", "output").
    names : tuple of str
        The name of each gain.
    make_law : callable
        ``theta (p,), dt -> DiscreteLaw``.
    scale : ndarray, shape (p,)
        Typical size of each gain; the optimiser works on ``theta / scale``.
    C : ndarray, shape (p, 4), optional
        For static output feedback on the ideal state, ``u = -theta . C x``; it gives
        the continuous model as well.
    """

    name: str
    names: tuple[str, ...]
    make_law: Callable[[np.ndarray, float], DiscreteLaw] = field(repr=False)
    scale: np.ndarray
    C: np.ndarray | None = None

    @property
    def size(self) -> int:
        return len(self.names)


def fslqr_family(car: QuarterCar) -> LawFamily:
    """The law of eq. 22 with free K1 (travel) and K3 (travel rate): what FSLQR runs.

    It reads the noisy travel and acceleration sensors and its own last force; K2 = 0
    and K4 = -K3 as in the paper, with the nominal car's ms, ks, cs (eq. 21-22).
    """

    def make_law(theta, dt):
        k1, k3 = theta
        return FSLQR(np.array([k1, 0.0, k3, -k3]), car).law(dt)

    return LawFamily("fslqr", ("K1", "K3"), make_law, np.array([1e4, 1e3]),
                     C=np.array([IDEAL_SIGNALS["suspension_travel"], IDEAL_SIGNALS["travel_rate"]]))


def output_family(signals: Sequence[str] = ("suspension_travel", "travel_rate")) -> LawFamily:
    """Static output feedback ``u = -sum_i K_i s_i`` on ideal signals of :data:`IDEAL_SIGNALS`.

    Raises
    ------
    SuspensionError
        No signal, a repeated one or an unknown name.
    """
    signals = tuple(signals)
    if not signals:
        raise SuspensionError("outputs must name at least one signal; allowed: "
                              f"{', '.join(IDEAL_SIGNALS)}", argument="outputs")
    for s in signals:
        if s not in IDEAL_SIGNALS:
            raise SuspensionError(f"output must be one of {', '.join(IDEAL_SIGNALS)}; got {s!r}",
                                  argument="outputs")
    if len(set(signals)) != len(signals):
        raise SuspensionError(f"outputs must not repeat a signal; got {list(signals)}",
                              argument="outputs")
    C = np.array([IDEAL_SIGNALS[s] for s in signals])
    if np.linalg.matrix_rank(C) < len(signals):
        raise SuspensionError(
            f"outputs {list(signals)} are linearly dependent (travel_rate is "
            "sprung_velocity - unsprung_velocity); drop one",
            argument="outputs",
        )
    typical = {"suspension_travel": 1e4, "tyre_deflection": 1e4}

    def make_law(theta, dt):
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                           -(np.asarray(theta) @ C)[None, :], "state", dt)

    scale = np.array([typical.get(s, 1e3) for s in signals])
    return LawFamily("output", signals, make_law, scale, C=C)


@dataclass(frozen=True, eq=False)
class _Problem:
    """Per-car affine closed loops: ``F = F0 + sum_i phi_i F_i`` and likewise G, Cz, Dz.

    ``phi`` are the scaled gains. Discrete: ``xi+ = F xi + G d``, ``z = Cz xi + Dz d`` with
    unit-variance ``d``; continuous: ``xi' = F xi + G w`` with unit-intensity ``w``, Dz = 0.
    The cost per car is ``E[z'z]``, i.e. eq. 10's integrand in stationarity.
    """

    F0: np.ndarray
    F: np.ndarray
    G0: np.ndarray
    G: np.ndarray
    C0: np.ndarray
    C: np.ndarray
    D0: np.ndarray
    D: np.ndarray
    discrete: bool
    keep: np.ndarray  # states of car and controller (the road's own pole left out)
    dt: float

    def at(self, phi):
        def comb(x0, xs):
            return x0 + np.tensordot(phi, xs, axes=1)
        return (comb(self.F0, self.F), comb(self.G0, self.G), comb(self.C0, self.C),
                comb(self.D0, self.D))

    def poles(self, phi) -> np.ndarray:
        """Equivalent continuous poles of car and controller, per car, 1/s."""
        F = self.at(phi)[0][:, self.keep][:, :, self.keep]
        lam = np.linalg.eigvals(F)
        if not self.discrete:
            return lam
        with np.errstate(divide="ignore", invalid="ignore"):  # z = 0 maps to -inf
            return np.log(lam.astype(complex)) / self.dt

    def stable(self, phi) -> bool:
        F = self.at(phi)[0]
        lam = np.linalg.eigvals(F)
        if self.discrete:
            return bool(np.all(np.abs(lam) < 1.0 - 1e-12))
        return bool(np.all(lam.real < 0.0))

    def cost_and_gradient(self, phi, *, gradient: bool = True):
        """Cost per car and its exact gradient (n_cars, p) from the adjoint Lyapunov equation."""
        F, G, Cz, Dz = self.at(phi)
        n = F.shape[0]
        costs = np.empty(n)
        grads = np.empty((n, len(phi)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            for b in range(n):
                Fb, Gb, Cb, Db = F[b], G[b], Cz[b], Dz[b]
                V, Qz = Gb @ Gb.T, Cb.T @ Cb
                if self.discrete:
                    S = scipy.linalg.solve_discrete_lyapunov(Fb, V, method="direct")
                else:
                    S = scipy.linalg.solve_continuous_lyapunov(Fb, -V)
                S = 0.5 * (S + S.T)
                costs[b] = np.trace(Cb @ S @ Cb.T) + np.sum(Db * Db)
                if not gradient:
                    continue
                if self.discrete:
                    P = scipy.linalg.solve_discrete_lyapunov(Fb.T, Qz, method="direct")
                    SF = S @ Fb.T
                else:
                    P = scipy.linalg.solve_continuous_lyapunov(Fb.T, -Qz)
                    SF = S
                P = 0.5 * (P + P.T)
                # Levine-Athans: dJ = 2 tr(P dF S F') + 2 tr(P dG G') + 2 tr(dCz S Cz')
                # + 2 tr(dDz Dz') (discrete); continuous: 2 tr(P dF S) + ..., Dz = 0.
                PG, CS = P @ Gb, S @ Cb.T
                for i in range(len(phi)):
                    grads[b, i] = 2.0 * (np.sum(P * (self.F[i, b] @ SF))
                                         + np.sum(PG * self.G[i, b])
                                         + np.sum(self.C[i, b] * CS.T)
                                         + np.sum(self.D[i, b] * Db))
        return costs, grads


def _weight_root(weights) -> np.ndarray:
    q = np.array(check_vector("weights", weights, 4))
    if np.any(q < 0):
        bad = int(np.argmax(q < 0))
        raise SuspensionError(f"weights[{bad}] must be >= 0; got {q[bad]!r}",
                              argument=f"weights[{bad}]")
    return np.sqrt(q)


def _discrete_problem(family, batch, weights, road, noise, dt) -> _Problem:
    """The affine basis from the simulator's own closed loop (exact for what runs)."""
    w = _weight_root(weights)
    p = family.size

    def loop(theta):
        lp = closed_loop(batch, family.make_law(np.asarray(theta, float), dt), road, noise, dt)
        # z = sqrt(W) [swsc, dtlc, acc, force]: eq. 10 with Qr = diag(q1..q3) and q4 u^2
        return lp.F, lp.G, w[None, :, None] * lp.H[:, :4], w[None, :, None] * lp.J[:, :4]

    base = loop(np.zeros(p))
    parts = [[], [], [], []]
    for i in range(p):
        e = np.zeros(p)
        e[i] = family.scale[i]
        for k, (x1, x0) in enumerate(zip(loop(e), base)):
            parts[k].append(x1 - x0)
    F, G, C, D = (np.array(x) if x else np.zeros((0,) + b.shape) for x, b in zip(parts, base))
    n = base[0].shape[1]
    keep = np.array([i for i in range(n) if i != 4])
    return _Problem(base[0], F, base[1], G, base[2], C, base[3], D, True, keep, dt)


def _continuous_problem(family, batch, weights, road) -> _Problem:
    """Continuous plant, road filter of eq. 24 and ``u = -theta . C x`` on the ideal state."""
    if family.C is None:
        raise SuspensionError(f"structure {family.name!r} has no continuous model")
    w = _weight_root(weights)
    m = batch.matrices()
    nv, p = len(batch), family.size
    a, bg = road.pole, road.gain
    A0 = np.zeros((nv, 5, 5))
    A0[:, :4, :4] = m.A
    A0[:, :4, 4:5] = -a * m.E  # zr' = -a zr + b w enters x' through E (eq. 24)
    A0[:, 4, 4] = -a
    G0 = np.zeros((nv, 5, 1))
    G0[:, :4, :] = bg * m.E
    G0[:, 4, 0] = bg
    G0 *= math.sqrt(WHITE_NOISE_INTENSITY)
    C0 = np.zeros((nv, 4, 5))
    C0[:, :3, :4] = m.Cr
    Fs, Cs = [], []
    for i in range(p):
        Ki = np.zeros((1, 5))
        Ki[0, :4] = -family.scale[i] * family.C[i]  # u = Ki xi per unit of phi_i
        Fs.append(np.concatenate([m.B, np.zeros((nv, 1, 1))], axis=1) @ Ki)
        Ci = np.zeros((nv, 4, 5))
        Ci[:, :3, :] = m.Dr @ Ki
        Ci[:, 3, :] = Ki
        Cs.append(Ci)
    W = w[None, :, None]
    zeros_g = np.zeros((p, nv, 5, 1))
    return _Problem(A0, np.array(Fs), G0, zeros_g, W * C0, W[None] * np.array(Cs),
                    np.zeros((nv, 4, 1)), np.zeros((p, nv, 4, 1)), False,
                    np.arange(4), 0.0)


def _damping(poles: np.ndarray) -> float:
    """Smallest damping ratio -Re(s)/|s| over the poles (a deadbeat pole, s = -inf, is 1)."""
    s = poles[np.isfinite(poles)]
    mag = np.abs(s)
    return float(np.min(np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 1.0),
                        initial=1.0))


def _bfgs(fun, x0, *, max_iter, tol):
    """Quasi-Newton descent that accepts only steps with a finite, lower merit.

    ``fun`` returns (value, gradient) with value = inf outside the feasible set, so the
    backtracking line search keeps every iterate stabilising.
    """
    x = np.array(x0, dtype=float)
    fx, g = fun(x)
    Hinv = np.eye(x.size)
    it = 0
    converged = False
    for it in range(1, max_iter + 1):
        d = -Hinv @ g
        slope = float(g @ d)
        if slope >= 0:
            Hinv = np.eye(x.size)
            d, slope = -g, -float(g @ g)
        t, accepted = 1.0, False
        while t > 1e-14:
            xn = x + t * d
            fn, gn = fun(xn)
            if math.isfinite(fn) and fn <= fx + 1e-4 * t * slope:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            converged = True  # no descent left to the precision of the cost
            break
        s, y = xn - x, gn - g
        sy = float(s @ y)
        if sy > 1e-12 * np.linalg.norm(s) * np.linalg.norm(y):
            if it == 1:
                Hinv = np.eye(x.size) * sy / float(y @ y)
            rho = 1.0 / sy
            Vm = np.eye(x.size) - rho * np.outer(s, y)
            Hinv = Vm @ Hinv @ Vm.T + rho * np.outer(s, s)
        drop = fx - fn
        x, fx, g = xn, fn, gn
        if drop <= tol * max(abs(fx), 1e-300) and np.max(np.abs(s)) <= 1e-6 * max(
                1.0, np.max(np.abs(x))):
            converged = True
            break
    return x, fx, g, it, converged


@dataclass(frozen=True, eq=False)
class H2Design:
    """An H2-optimal gain of a law structure and what it costs.

    Attributes
    ----------
    structure : str
        "fslqr" (the eq. 22 law on the noisy sensors) or "output" (ideal signals).
    gain_names : tuple of str
    gains : ndarray, shape (p,)
        The optimal gains, N/m or N s/m.
    weights : tuple
        (q1, q2, q3, q4) of the cost (eq. 10).
    model : {"discrete", "continuous"}
        The closed loop the cost was minimised on.
    cost : float
        The aggregate (mean or worst case over the cars) of E[y_r' Qr y_r + q4 u^2].
    costs : ndarray, shape (n_cars,)
        The cost on each car of the design set.
    ms, mu : ndarray
        The masses of the design set.
    aggregate : {"mean", "max"}
    min_damping : float or None
        The damping ratio required of every pole, if any.
    damping : float
        The smallest damping ratio of car and controller over the set.
    spectral_radius : float
        The largest over the set of the discrete loop (car and controller), < 1.
    iterations : int
    converged : bool
    gradient_norm : float
        Of the aggregate cost at the optimum, in the scaled gains.
    baselines : dict of str to float
        The same aggregate cost of passive, full-state LQR (the floor) and the paper's
        FSLQR on the same cars, road and noise (discrete loop).
    """

    structure: str
    gain_names: tuple[str, ...]
    gains: np.ndarray
    weights: tuple[float, float, float, float]
    model: str
    cost: float
    costs: np.ndarray
    ms: np.ndarray
    mu: np.ndarray
    aggregate: str
    min_damping: float | None
    damping: float
    spectral_radius: float
    iterations: int
    converged: bool
    gradient_norm: float
    baselines: dict[str, float]
    C: np.ndarray = field(repr=False)

    @property
    def gain(self) -> np.ndarray:
        """The gain as a full-state row K (u = -K x): ``gains . C``."""
        return self.gains @ self.C

    def to_dict(self) -> dict:
        return {
            "structure": self.structure, "gain_names": list(self.gain_names),
            "gains": self.gains.tolist(), "model": self.model, "cost": self.cost,
            "costs": self.costs.tolist(), "aggregate": self.aggregate,
            "min_damping": self.min_damping, "damping": self.damping,
            "spectral_radius": self.spectral_radius, "iterations": self.iterations,
            "converged": self.converged, "gradient_norm": self.gradient_norm,
            "baselines": dict(self.baselines),
        }


def h2_cost(
    controller: Controller,
    *,
    car: QuarterCar = PAPER_VEHICLE,
    batch: VehicleBatch | None = None,
    weights=PAPER_LQR_WEIGHTS,
    road: RandomRoad = DEFAULT_ROAD,
    noise: SensorNoise = DEFAULT_NOISE,
    dt: float = 1e-3,
) -> np.ndarray:
    """The stationary cost E[y_r' Qr y_r + q4 u^2] of eq. 10 per car, on the discrete loop.

    Infinite for a car that the controller does not stabilise.

    Examples
    --------
    >>> from suspensim.controllers import Passive
    >>> float(h2_cost(Passive())[0]) > 0
    True
    """
    if not isinstance(road, RandomRoad):
        raise SuspensionError(f"the H2 cost needs a RandomRoad; got {type(road).__name__}")
    dt = check_positive("dt", dt)
    batch = VehicleBatch.repeat(car, 1) if batch is None else batch
    fam = LawFamily("fixed", (), lambda theta, dt_: controller.law(dt_), np.zeros(0))
    prob = _discrete_problem(fam, batch, weights, road, noise, dt)
    out = np.full(len(batch), np.inf)
    rho = np.max(np.abs(np.linalg.eigvals(prob.F0)), axis=-1)
    ok = rho < 1.0
    if np.any(ok):
        sub = _Problem(prob.F0[ok], prob.F[:, ok], prob.G0[ok], prob.G[:, ok],
                       prob.C0[ok], prob.C[:, ok], prob.D0[ok], prob.D[:, ok], True,
                       prob.keep, dt)
        out[ok] = sub.cost_and_gradient(np.zeros(0), gradient=False)[0]
    return out


def _aggregate(costs, grads, how, tau):
    if how == "mean":
        return float(np.mean(costs)), np.mean(grads, axis=0)
    # smooth worst case: tau log sum exp(J_b / tau) >= max J_b, within tau log n of it
    top = float(np.max(costs))
    w = np.exp((costs - top) / tau)
    total = float(np.sum(w))
    return top + tau * math.log(total), (w / total) @ grads


def optimise_family(
    family: LawFamily,
    batch: VehicleBatch,
    *,
    weights=PAPER_LQR_WEIGHTS,
    road: RandomRoad = DEFAULT_ROAD,
    noise: SensorNoise = DEFAULT_NOISE,
    dt: float = 1e-3,
    model: Model = "discrete",
    aggregate: Aggregate = "mean",
    min_damping: float | None = None,
    initial=None,
    max_iter: int = 200,
    baseline_car: QuarterCar | None = None,
) -> H2Design:
    """Minimise the H2 cost of eq. 10 over the gains of ``family`` on every car of ``batch``.

    Exact gradients from the adjoint Lyapunov equation; a quasi-Newton descent whose line
    search refuses any step that destabilises a car (or, with ``min_damping``, that leaves
    the damping requirement, enforced by a log barrier). A start that is not feasible is
    first moved into the feasible set by maximising the worst margin.

    Raises
    ------
    SuspensionError
        A bad option; an initial gain that does not stabilise every car; a damping
        requirement that the structure cannot meet on every car.
    """
    check_choice("model", model, ("discrete", "continuous"))
    check_choice("aggregate", aggregate, ("mean", "max"))
    max_iter = check_int("max_iter", max_iter, minimum=1)
    dt = check_positive("dt", dt)
    if not isinstance(road, RandomRoad):
        raise SuspensionError(f"the H2 design needs a RandomRoad; got {type(road).__name__}")
    if min_damping is not None:
        min_damping = float(min_damping)
        if not 0.0 <= min_damping < 1.0:
            raise SuspensionError(f"min_damping must be in [0, 1); got {min_damping!r}",
                                  argument="min_damping")
    q = tuple(float(v) for v in check_vector("weights", weights, 4))
    if model == "discrete":
        prob = _discrete_problem(family, batch, q, road, noise, dt)
    else:
        prob = _continuous_problem(family, batch, q, road)

    def margin(phi):
        return _damping(prob.poles(phi).ravel()) - min_damping

    starts = [np.zeros(family.size)]
    if initial is not None:
        theta0 = np.array(check_vector("initial", initial, family.size))
        phi0 = theta0 / family.scale
        if not prob.stable(phi0):
            raise SuspensionError(
                f"initial gains {theta0.tolist()} do not stabilise every car of the design "
                f"set with structure {family.name!r}; start from a stabilising gain "
                "(all zeros, the passive car, always is one)"
            )
        starts = [phi0]
    else:
        # the paper's FSLQR / LQR gains as starts too, where they stabilise
        ref = lqr_design(batch.nominal, PAPER_FSLQR_WEIGHTS).gain
        ref2 = lqr_design(batch.nominal, q).gain if q[2] + q[3] > 0 else ref
        for k in (ref, ref2):
            if family.C is not None:
                theta = np.linalg.lstsq(family.C.T, k, rcond=None)[0]
                if prob.stable(theta / family.scale):
                    starts.append(theta / family.scale)

    def evaluate(phi):
        """Costs and gradients per car, or None where some car is not stabilised."""
        if not prob.stable(phi):
            return None
        costs, grads = prob.cost_and_gradient(phi)
        if not np.all(np.isfinite(costs)) or np.any(costs < 0):
            return None
        return costs, grads

    scored = []
    for phi in starts:
        found = evaluate(phi)
        if found is not None:
            scored.append((float(np.mean(found[0])), phi))
    if not scored:
        raise SuspensionError(
            f"no stabilising start found for structure {family.name!r}; give initial="
        )
    phi = min(scored, key=lambda t: t[0])[1]
    costs0 = evaluate(phi)[0]
    tau = 1e-3 * float(np.mean(costs0))

    if min_damping is not None and margin(phi) <= 0:
        phi = _reach_damping(prob, phi, margin, family, min_damping)

    mus = [0.0] if min_damping is None else [1e-2, 1e-4, 1e-6]
    iterations, converged = 0, False
    g = np.zeros(family.size)
    for mu in mus:
        scale_mu = mu * float(np.mean(costs0))

        def merit(phi_):
            found = evaluate(phi_)
            if found is None:
                return math.inf, None
            f, grad = _aggregate(*found, aggregate, tau)
            if scale_mu:
                m = margin(phi_)
                if m <= 0:
                    return math.inf, None
                h = 1e-6
                dm = np.array([(margin(phi_ + h * e) - margin(phi_ - h * e)) / (2 * h)
                               for e in np.eye(family.size)])
                f, grad = f - scale_mu * math.log(m), grad - scale_mu * dm / m
            return f, grad

        phi, _, g, its, converged = _bfgs(merit, phi, max_iter=max_iter, tol=1e-12)
        iterations += its

    costs = evaluate(phi)[0]
    if aggregate == "mean":
        value = float(np.mean(costs))
    else:
        value = float(np.max(costs))
    disc = _discrete_problem(family, batch, q, road, noise, dt) if model != "discrete" else prob
    F = disc.at(phi)[0][:, disc.keep][:, :, disc.keep]
    rho = float(np.max(np.abs(np.linalg.eigvals(F))))
    baselines = _baselines(batch, q, road, noise, dt, aggregate)
    return H2Design(
        structure=family.name, gain_names=family.names, gains=phi * family.scale,
        weights=q, model=model, cost=value, costs=costs, ms=batch.ms, mu=batch.mu,
        aggregate=aggregate, min_damping=min_damping,
        damping=_damping(disc.poles(phi).ravel()), spectral_radius=rho,
        iterations=iterations, converged=converged,
        gradient_norm=float(np.linalg.norm(g)), baselines=baselines,
        C=family.C if family.C is not None else np.zeros((family.size, 4)),
    )


def _reach_damping(prob, phi, margin, family, min_damping):
    """Move ``phi`` to where every pole is damped at least ``min_damping`` (or raise)."""
    import scipy.optimize

    res = scipy.optimize.minimize(lambda p: -min(margin(p), 1e-3), phi, method="Nelder-Mead",
                                  options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 2000})
    best = res.x if margin(res.x) > margin(phi) else phi
    if margin(best) <= 0 or not prob.stable(best):
        raise SuspensionError(
            f"min_damping = {min_damping:g} is infeasible for structure {family.name!r} "
            f"({', '.join(family.names)}) on the design set: the best damping ratio reached "
            f"is {margin(best) + min_damping:.4g}; lower min_damping or add signals"
        )
    return best


def _baselines(batch, weights, road, noise, dt, aggregate) -> dict[str, float]:
    agg = np.mean if aggregate == "mean" else np.max
    car = batch.nominal
    ctrls = {"passive": Passive(), "lqr": FullStateLQR.from_weights(car, PAPER_LQR_WEIGHTS),
             "fslqr": FSLQR.from_weights(car, PAPER_FSLQR_WEIGHTS)}
    if weights[2] + weights[3] > 0 and tuple(weights) != PAPER_LQR_WEIGHTS:
        ctrls["lqr"] = FullStateLQR.from_weights(car, weights)
    return {k: float(agg(h2_cost(c, batch=batch, weights=weights, road=road, noise=noise,
                                 dt=dt))) for k, c in ctrls.items()}


def h2_design(
    car: QuarterCar = PAPER_VEHICLE,
    *,
    structure: Literal["fslqr", "output"] = "fslqr",
    outputs: Sequence[str] = ("suspension_travel", "travel_rate"),
    weights=PAPER_LQR_WEIGHTS,
    road: RandomRoad = DEFAULT_ROAD,
    noise: SensorNoise = DEFAULT_NOISE,
    dt: float = 1e-3,
    model: Model = "discrete",
    min_damping: float | None = None,
    initial=None,
    max_iter: int = 200,
) -> H2Design:
    """The H2-optimal gain of a law structure on the nominal car.

    ``structure="fslqr"`` optimises K1, K3 of the eq. 22 law that FSLQR runs (noisy
    travel and acceleration sensors, one-step delay); ``structure="output"`` a static
    feedback on the ideal ``outputs`` (names of :data:`IDEAL_SIGNALS`; all four states give
    unrestricted static state feedback, whose optimum is the LQR gain in continuous time).
    The cost is eq. 10 (Q, N, R of :func:`~suspensim.controllers.lqr_weights`) per unit
    time under the random road and the sensor noise.

    Examples
    --------
    >>> d = h2_design()
    >>> d.cost < d.baselines["fslqr"]
    True
    """
    check_choice("structure", structure, ("fslqr", "output"))
    family = fslqr_family(car) if structure == "fslqr" else output_family(outputs)
    return optimise_family(family, VehicleBatch.repeat(car, 1), weights=weights, road=road,
                           noise=noise, dt=dt, model=model, min_damping=min_damping,
                           initial=initial, max_iter=max_iter)


@dataclass(frozen=True, eq=False)
class H2FSLQR(FSLQR):
    """The eq. 22 sensor-only law with H2-optimal K1, K3 (see :func:`h2_design`)."""

    name = "h2"

    @classmethod
    def designed(cls, car: QuarterCar = PAPER_VEHICLE, **options) -> H2FSLQR:
        d = h2_design(car, structure="fslqr", **options)
        return cls(d.gain, car, d)


@dataclass(frozen=True, eq=False)
class StaticOutputFeedback(Controller):
    """``u = -sum_i K_i s_i`` on ideal signals (names of :data:`IDEAL_SIGNALS`)."""

    gains: np.ndarray
    outputs: tuple[str, ...]
    design: H2Design | None = None
    name = "sof"

    def __post_init__(self):
        fam = output_family(self.outputs)
        object.__setattr__(self, "outputs", fam.names)
        object.__setattr__(self, "gains",
                           np.array(check_vector("gains", self.gains, fam.size)))

    @property
    def gain(self) -> np.ndarray:
        """As a full-state row K, u = -K x."""
        return self.gains @ np.array([IDEAL_SIGNALS[s] for s in self.outputs])

    def law(self, dt: float) -> DiscreteLaw:
        return output_family(self.outputs).make_law(self.gains, dt)

    def describe(self) -> dict:
        out = {"controller": self.name, "outputs": list(self.outputs),
               "gains": self.gains.tolist(), "gain": self.gain.tolist()}
        if self.design is not None:
            out["weights"] = list(self.design.weights)
            out["cost"] = self.design.cost
        return out


@functools.lru_cache(maxsize=32)
def cached_h2(car: QuarterCar, weights: tuple) -> H2FSLQR:
    """The default H2 law for ``car`` and ``weights`` (the registry calls this often)."""
    return H2FSLQR.designed(car, weights=weights)

