"""FSLQR against the methods that answer its question directly: one table, same work.

Every number is exact (stationary statistics and poles of the discrete closed loop, no
simulation, no sampling error). After the table, each law is set against FSLQR in words.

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
#: The columns set against FSLQR in words: (key, what it is, True if larger is better).
CRITERIA = (("cost", "the paper's cost on the nominal car", False),
            ("worst", "the worst cost over the mass corners", False),
            ("aw", "ISO 2631 weighted acceleration", False),
            ("decay", "the slowest decay rate over the mass ranges", True))


def in_words(name: str, row: dict, fslqr: dict) -> str:
    """Where ``name`` wins and loses against FSLQR, by more than 1 %."""
    wins, losses = [], []
    for key, what, larger_better in CRITERIA:
        ratio = row[key] / fslqr[key]
        if abs(ratio - 1.0) <= 0.01:
            continue
        better = ratio > 1.0 if larger_better else ratio < 1.0
        (wins if better else losses).append(f"{what} ({row[key]:.4g} vs {fslqr[key]:.4g})")
    text = f"{name} ({READS[name]}): "
    text += ("wins on " + ", ".join(wins)) if wins else "wins on nothing"
    text += ("; loses on " + ", ".join(losses)) if losses else "; loses on nothing"
    return text + "."


def main() -> None:
    corners = vehicle_set(PAPER_VEHICLE, PAPER_RANGES)
    rows = {}
    print("All exact (Lyapunov statistics and poles, class C at 35 km/h, paper's car):")
    print(f"{'law':8s} {'reads':25s} {'cost':>8s} {'worst':>8s} {'aw':>7s} "
          f"{'rho_max':>10s} {'zeta_min':>8s} {'decay 1/s':>9s}")
    for name in NAMES:
        ctrl = make_controller(name, PAPER_VEHICLE)
        cost = h2_cost(ctrl, road=ROAD)[0]
        worst = np.max(h2_cost(ctrl, batch=corners, road=ROAD))
        aw = exact_weighted_rms(ctrl, ROAD)
        m = worst_case_margin(ctrl, PAPER_VEHICLE, PAPER_RANGES)
        rows[name] = {"cost": cost, "worst": worst, "aw": aw, "decay": m.decay_rate}
        print(f"{name:8s} {READS[name]:25s} {cost:8.4f} {worst:8.4f} {aw:7.4f} "
              f"{m.spectral_radius:10.7f} {m.damping:8.4f} {m.decay_rate:9.4f}   "
              f"{comfort_category(aw)[-1]}")
    print("\nAgainst FSLQR (cost, worst and aw: smaller is better; decay: larger is better):")
    for name in NAMES:
        if name != "fslqr":
            print("- " + in_words(name, rows[name], rows["fslqr"]))


if __name__ == "__main__":
    main()
