"""FSLQR against the methods that answer its question directly: one table, same work.

Run: python examples/beyond_the_paper.py   (about 15 s)
"""

from __future__ import annotations

import numpy as np

from suspensim import (
    PAPER_RANGES,
    PAPER_VEHICLE,
    RandomRoad,
    comfort_category,
    exact_weighted_rms,
    h2_cost,
    make_controller,
    vehicle_set,
    worst_case_margin,
)

ROAD = RandomRoad("C", 35.0)
NAMES = ("passive", "lqr", "lqg", "fslqr", "h2", "robust", "skyhook", "pid")
#: What each law needs from the car.
READS = {"passive": "-", "lqr": "ideal state", "lqg": "2 noisy sensors + filter",
         "fslqr": "2 noisy sensors", "h2": "2 noisy sensors", "robust": "2 noisy sensors",
         "skyhook": "accelerometer", "pid": "accelerometer"}


def main() -> None:
    corners = vehicle_set(PAPER_VEHICLE, PAPER_RANGES)
    print(f"{'law':8s} {'reads':25s} {'cost':>8s} {'worst':>8s} {'aw':>7s} "
          f"{'rho_max':>10s} {'zeta_min':>8s} {'decay 1/s':>9s}")
    for name in NAMES:
        ctrl = make_controller(name, PAPER_VEHICLE)
        cost = h2_cost(ctrl, road=ROAD)[0]
        worst = np.max(h2_cost(ctrl, batch=corners, road=ROAD))
        aw = exact_weighted_rms(ctrl, ROAD)
        m = worst_case_margin(ctrl, PAPER_VEHICLE, PAPER_RANGES)
        print(f"{name:8s} {READS[name]:25s} {cost:8.4f} {worst:8.4f} {aw:7.4f} "
              f"{m.spectral_radius:10.7f} {m.damping:8.4f} {m.decay_rate:9.4f}   "
              f"{comfort_category(aw)[-1]}")


if __name__ == "__main__":
    main()
