"""Design the paper's controllers and compare them on a class-C road, from Python."""

from suspensim import (
    FSLQR,
    PAPER_VEHICLE,
    PID,
    FullStateLQR,
    Passive,
    RandomRoad,
    compare,
    fslqr_design,
    improvement,
    stationary_stats,
)

car = PAPER_VEHICLE
design = fslqr_design(car, seed=0)
print(f"FSLQR weights {design.weights}, objective {design.objective:.4g}, "
      f"K3 + K4 = {design.constraint_residual:.2g}")

controllers = {
    "passive": Passive(),
    "lqr": FullStateLQR.designed(car, weights=(2, 1, 5, 0)),
    "fslqr (Table 2)": FSLQR.designed(car, weights=(1, 9990, 2197, 0)),
    "fslqr (optimised)": FSLQR(design.gain, car, design),
    "pid": PID(ki=80_000),
}
road = RandomRoad("C", speed_kmh=35)

exact = {name: stationary_stats(c, road, car=car).mean_rms() for name, c in controllers.items()}
runs = compare(controllers, road, car=car, duration=20.0, samples=50, seed=1, record="stats")
print("RMS: exact = stationary statistics (Lyapunov, no sampling error); "
      "simulated = 50 cars x 20 s (Monte Carlo)")
print(f"{'controller':20s} {'SWSc':>8s} {'DTLc':>8s} {'acc':>8s} {'acc gain':>9s} {'acc':>10s}")
print(f"{'':20s} {'exact':>8s} {'exact':>8s} {'exact':>8s} {'exact':>9s} {'simulated':>10s}")
for name, res in runs.items():
    m = res.mean_rms()
    gain = improvement(exact[name]["acc"], exact["passive"]["acc"])
    print(f"{name:20s} {exact[name]['swsc']:8.4f} {exact[name]['dtlc']:8.4f} "
          f"{exact[name]['acc']:8.4f} {gain:+8.1f}% {m['acc']:10.4f}")
