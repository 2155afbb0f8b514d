"""Robust H2 design over the mass ranges and the worst-case stability margin."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from suspensim import PAPER_RANGES, QuarterCar
from suspensim.analysis import closed_loop_poles
from suspensim.controllers import FSLQR, Passive, h2_cost, h2_design
from suspensim.controllers.robust import (
    RobustFSLQR,
    robust_design,
    vehicle_set,
    worst_case_margin,
)
from suspensim._checks import SuspensionError

CAR = QuarterCar()


@pytest.fixture(scope="module")
def worst():
    return robust_design(CAR, design_set="corners", aggregate="max")


@pytest.fixture(scope="module")
def damped():
    return robust_design(CAR, design_set="corners", aggregate="max", min_damping=0.12)


def _damping(ctrl, ms, mu):
    s = closed_loop_poles(ctrl, car=CAR.replace(ms=float(ms), mu=float(mu)))
    s = s[np.isfinite(s)]
    assert np.all(s.real < 0)
    return float(np.min(-s.real / np.abs(s)))


def test_corner_set_is_nominal_plus_the_four_corners():
    b = vehicle_set(CAR, PAPER_RANGES)
    assert len(b) == 5
    assert {(a, c) for a, c in zip(b.ms, b.mu)} == {(962.0, 114.0), (950.0, 110.0),
                                                    (950.0, 118.0), (974.0, 110.0),
                                                    (974.0, 118.0)}


def test_worst_case_design_beats_the_nominal_design_on_its_own_criterion(worst):
    batch = vehicle_set(CAR, PAPER_RANGES)
    nominal = h2_design(CAR)
    nominal_worst = np.max(h2_cost(FSLQR(nominal.gain, CAR), batch=batch))
    assert worst.cost <= nominal_worst * (1 + 1e-9)
    assert worst.cost == pytest.approx(np.max(worst.costs), rel=1e-12)
    # the costs are those of the law that runs, car by car
    np.testing.assert_allclose(h2_cost(RobustFSLQR(worst.gain, CAR), batch=batch),
                               worst.costs, rtol=1e-7)


def test_every_design_car_is_damped_which_the_nominal_design_does_not_ensure(damped):
    ctrl = RobustFSLQR(damped.gain, CAR, damped)
    assert min(_damping(ctrl, ms, mu) for ms, mu in zip(damped.ms, damped.mu)) >= 0.12 - 1e-6
    nominal = h2_design(CAR, min_damping=0.12)
    law = FSLQR(nominal.gain, CAR)
    assert min(_damping(law, ms, mu) for ms, mu in zip(damped.ms, damped.mu)) < 0.12


def test_mean_design_over_sampled_cars():
    d = robust_design(CAR, design_set="sampled", samples=6, seed=3, aggregate="mean")
    assert len(d.costs) == 6 and d.cost == pytest.approx(np.mean(d.costs))
    assert d.spectral_radius < 1 and d.cost < d.baselines["fslqr"]


def test_passive_margin_is_the_plant_eigenvalues():
    m = worst_case_margin(Passive(), CAR, PAPER_RANGES, grid=3)
    # independent: the sampled passive car has poles exp(eig(A) dt) exactly (no controller)
    rho = []
    for ms in (950.0, 962.0, 974.0):
        for mu in (110.0, 114.0, 118.0):
            A = CAR.replace(ms=ms, mu=mu).matrices().A
            rho.append(np.max(np.abs(np.exp(scipy.linalg.eigvals(A) * 1e-3))))
    assert m.spectral_radius == pytest.approx(max(rho), rel=1e-12)
    assert m.cars == 9 and m.stable


def test_an_unstable_controller_has_margin_above_one():
    bad = FSLQR(np.array([1e6, 0.0, -1e5, 1e5]), CAR)
    assert not worst_case_margin(bad, CAR, PAPER_RANGES).stable


def test_errors():
    with pytest.raises(SuspensionError, match="grid must be an integer >= 2"):
        worst_case_margin(Passive(), CAR, PAPER_RANGES, grid=1)
    with pytest.raises(SuspensionError, match="kind must be one of"):
        vehicle_set(CAR, PAPER_RANGES, kind="all")
    with pytest.raises(SuspensionError, match="aggregate must be one of"):
        robust_design(CAR, aggregate="median")
    with pytest.raises(SuspensionError, match="initial gains .* do not stabilise every car"):
        robust_design(CAR, initial=(1e6, -1e5))
    with pytest.raises(SuspensionError, match="infeasible"):
        robust_design(CAR, structure="output", outputs=("suspension_travel",),
                      min_damping=0.5)


def test_the_old_name_of_the_design_set_still_works_and_says_so():
    from suspensim._checks import SuspensimDeprecationWarning

    with pytest.warns(SuspensimDeprecationWarning, match="'vehicles' is deprecated.*'design_set'"):
        old = robust_design(CAR, vehicles="sampled", samples=3, seed=1, max_iter=3)
    new = robust_design(CAR, design_set="sampled", samples=3, seed=1, max_iter=3)
    np.testing.assert_array_equal(old.gains, new.gains)
