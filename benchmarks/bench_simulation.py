"""Throughput of the batched simulator against python-control, SciPy and the NumPy RNG floor.

Run with plain python::

    python benchmarks/bench_simulation.py            # the full run (a few minutes)
    python benchmarks/bench_simulation.py --quick    # smaller work, for a smoke test
    python benchmarks/bench_simulation.py --fullcar  # the full car beside python-control

The work is the issue's: 1,000 vehicles x 10 s at 1 kHz, a class-C random road at 35 km/h,
the FSLQR law reading noisy sensors, masses sampled from Table 1's ranges. A "step" is one
vehicle advanced by one time step. The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

from suspensim.actuator import IDEAL_ACTUATOR, Actuator
from suspensim import bodysim
from suspensim.bodies import FullCar
from suspensim.bodyloop import body_closed_loop
from suspensim.bodysim import body_gain
from suspensim.closedloop import closed_loop
from suspensim.controllers import make_controller
from suspensim.roads import RandomRoad
from suspensim.sensors import DEFAULT_NOISE
from suspensim.sampling import sample_batch, vehicle_streams
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_RANGES, PAPER_VEHICLE

DT = 1e-3
ROAD = RandomRoad("C", 35.0)
SEED = 2023


def best_of(repeats, func):
    """Smallest wall time of ``repeats`` calls (the machine is shared: the minimum is the
    run least disturbed by other work)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def reference_inputs(n, steps):
    """Each car's closed loop and its input sequence d[k], drawn from the NumPy streams."""
    ctrl = make_controller("fslqr", PAPER_VEHICLE)
    batch = sample_batch(PAPER_VEHICLE, PAPER_RANGES, SEED, range(n))
    loop = closed_loop(batch, ctrl.law(DT), ROAD, DEFAULT_NOISE, DT)
    cars = []
    for b in range(n):
        _, g_road, g_noise = vehicle_streams(SEED, b)
        e = g_road.standard_normal(steps + 1)
        d = np.vstack([e[1:], g_noise.standard_normal((steps, 2)).T])
        x0 = np.zeros(loop.n_states)
        x0[4] = ROAD.height_std * e[0]
        cars.append((loop.F[b], loop.G[b], loop.H[b], loop.J[b], x0, d))
    return cars


def bench_python_control(cars, steps, repeats):
    import control

    t = DT * np.arange(steps)

    def run():
        for F, G, H, J, x0, d in cars:
            control.forced_response(control.ss(F, G, H, J, DT), T=t, U=d, X0=x0)

    return len(cars) * steps / best_of(repeats, run)


#: The full car's road: class C at 100 km/h (a 97-step wheelbase delay line at 1 ms, so
#: 14 car states and 2 x 99 road states per car).
FULLCAR_ROAD = RandomRoad("C", 100.0)

#: The full car's law: the four-wheel finite-state law on its noisy sensors (travel at
#: every corner, three accelerometers, its last forces), as ``simulate`` runs it.
FULLCAR_CONTROLLER = "fslqr"


def fullcar_loop(ctrl, car):
    """The full car's closed loop that ``simulate`` runs: the law from
    ``bodysim.body_law`` (with the default sensor noise) where it exists, else the state
    feedback of ``bodysim.body_gain``."""
    body_law = getattr(bodysim, "body_law", None)
    if body_law is None:
        return body_closed_loop(car, FULLCAR_ROAD, dt=DT, gain=body_gain(ctrl, car))
    return body_closed_loop(car, FULLCAR_ROAD, dt=DT, law=body_law(ctrl, car, DT),
                            noise=DEFAULT_NOISE)


def bench_fullcar(n, steps, repeats, n_ref):
    """The full car under :data:`FULLCAR_CONTROLLER` on independent tracks: suspensim's
    kernel (streamed statistics, started at rest, masses sampled) and python-control's
    forced_response on the same loop (one car's F, G, H, J, every input of it a normal
    per step), in steps/s; then suspensim's with the RMS at the samples, as
    python-control's output is (the default, over all time, also sums ``s_k s_k'``);
    then each repeat's ratio of its own two runs, suspensim's default over
    python-control's (the first three each the best of the repeats).
    """
    import control

    car = FullCar()
    ctrl = make_controller(FULLCAR_CONTROLLER, PAPER_VEHICLE)
    duration = steps * DT
    # warm: the lanes' kernel loaded and its threads started (one car runs the narrow one)
    simulate(ctrl, FULLCAR_ROAD, car=car, duration=0.01, samples=n, start="rest")
    loop = fullcar_loop(ctrl, car)
    sys_ = control.ss(loop.F[0], loop.G[0], loop.H[0], loop.J[0], DT)
    t = DT * np.arange(steps)
    inputs = [np.random.default_rng(b).standard_normal((loop.G.shape[2], steps))
              for b in range(n_ref)]

    def ours(instant="continuous"):
        simulate(ctrl, FULLCAR_ROAD, car=car, duration=duration, samples=n, seed=SEED,
                 record="stats", start="rest", instant=instant)

    def ours_samples():
        ours("samples")

    def reference():
        for d in inputs:
            control.forced_response(sys_, T=t, U=d, X0=np.zeros(loop.n_states))

    # interleaved, each the best of its runs: the shared machine's speed drifts by a
    # third within minutes, and both should see the same phases of it
    best = [float("inf")] * 3
    paired = []
    for _ in range(repeats):
        times = [best_of(1, f) for f in (ours, reference, ours_samples)]
        best = [min(b, t) for b, t in zip(best, times)]
        # each repeat's ratio of the two runs made one after the other (python-control's
        # own speed moves by half between runs on this machine: a ratio of two bests can
        # pair a quiet moment of one with a busy one of the other)
        paired.append((n / times[0]) / (n_ref / times[1]))
    return (n * steps / best[0], n_ref * steps / best[1], loop.n_states,
            n * steps / best[2], paired)


def bench_scipy(cars, steps, repeats):
    from scipy import signal

    def run():
        for F, G, H, J, x0, d in cars:
            signal.dlsim((F, G, H, J, DT), d.T, x0=x0)

    return len(cars) * steps / best_of(repeats, run)


def bench_rng_floor(n, steps, repeats):
    """NumPy alone drawing the same numbers: per-car masses, road and noise streams."""
    road = np.empty(steps + 1)
    noise = np.empty((steps, 2))
    gens = [vehicle_streams(SEED, i) for i in range(n)]

    def draws_only():
        for mass, g_road, g_noise in gens:
            mass.random(2)
            g_road.standard_normal(out=road)
            g_noise.standard_normal(out=noise)

    def with_generators():
        for i in range(n):
            mass, g_road, g_noise = vehicle_streams(SEED, i)
            mass.random(2)
            g_road.standard_normal(out=road)
            g_noise.standard_normal(out=noise)

    # the draws-only floor needs fresh generators each repeat to draw the same numbers
    draw_time = float("inf")
    for _ in range(repeats):
        gens = [vehicle_streams(SEED, i) for i in range(n)]
        t0 = time.perf_counter()
        draws_only()
        draw_time = min(draw_time, time.perf_counter() - t0)
    return n * steps / draw_time, n * steps / best_of(repeats, with_generators)


def bench_suspensim(n, steps, repeats, record="stats", actuator=IDEAL_ACTUATOR,
                    comfort=False, instant="continuous"):
    ctrl = make_controller("fslqr", PAPER_VEHICLE)
    return n * steps / best_of(repeats, lambda: simulate(
        ctrl, ROAD, duration=steps * DT, samples=n, seed=SEED, record=record,
        actuator=actuator, comfort=comfort, instant=instant))


def bench_single_run(repeats):
    """One vehicle, 10 s, each of the four controllers of the paper (time series kept).

    Returns the wall time of the four runs, ms, and the part of it spent assembling the
    four closed loops (sampling the car, matrix exponential, the loop's matrices).
    """
    ctrls = [make_controller(name, PAPER_VEHICLE) for name in ("passive", "lqr", "fslqr", "pid")]

    def run():
        for c in ctrls:
            simulate(c, ROAD, duration=10.0, samples=1, seed=SEED)

    def assemble():
        for c in ctrls:
            batch = sample_batch(PAPER_VEHICLE, PAPER_RANGES, SEED, [0])
            closed_loop(batch, c.law(DT), ROAD, DEFAULT_NOISE, DT)

    run()
    return 1e3 * best_of(repeats, run), 1e3 * best_of(repeats, assemble)


def linear_fit(x, t):
    """Least squares t = a + b x; returns a, b and R^2."""
    x, t = np.asarray(x, float), np.asarray(t, float)
    b, a = np.polyfit(x, t, 1)
    r2 = 1.0 - np.sum((t - a - b * x) ** 2) / np.sum((t - t.mean()) ** 2)
    return a, b, r2


def bench_scaling(vehicles, durations, base_n, base_duration, repeats):
    ctrl = make_controller("fslqr", PAPER_VEHICLE)

    def timed(n, duration):
        return best_of(repeats, lambda: simulate(ctrl, ROAD, duration=duration, samples=n,
                                                 seed=SEED, record="stats"))

    tv = [timed(n, base_duration) for n in vehicles]
    td = [timed(base_n, d) for d in durations]
    return tv, td


_CHILD = textwrap.dedent("""
    import sys, time, json
    t0 = time.perf_counter()
    from suspensim.controllers import make_controller
    from suspensim.roads import RandomRoad
    from suspensim.simulation import simulate
    from suspensim.vehicle import PAPER_VEHICLE
    t_import = time.perf_counter() - t0
    n, duration = int(sys.argv[1]), float(sys.argv[2])
    ctrl = make_controller("fslqr", PAPER_VEHICLE)
    t1 = time.perf_counter()
    simulate(ctrl, RandomRoad("C", 35.0), duration=duration, samples=n, seed=2023,
             record="stats")
    t_run = time.perf_counter() - t1
    # VmHWM, not ru_maxrss: after fork + exec, ru_maxrss still counts the parent's pages
    with open("/proc/self/status") as status:
        hwm = next(int(line.split()[1]) for line in status if line.startswith("VmHWM"))
    print(json.dumps({"import_s": t_import, "run_s": t_run, "peak_rss_mib": hwm / 1024}))
""")


def child(n, duration, env=None):
    """Run the work in a fresh interpreter; its own peak RSS and timings."""
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n), str(duration)],
                         capture_output=True, text=True, check=True,
                         env={**os.environ, **(env or {})})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="Smaller work (smoke test).")
    parser.add_argument("--instants", action="store_true",
                        help="Only the streamed throughput, continuous-time RMS (the default) "
                             "beside at-the-samples RMS, interleaved.")
    parser.add_argument("--fullcar", action="store_true",
                        help="Only the full car's throughput beside python-control's.")
    parser.add_argument("--repeats", type=int, default=3, help="Best of this many runs.")
    parser.add_argument("--memory-vehicles", type=int, default=100_000,
                        help="Vehicles of the streamed-statistics memory run.")
    args = parser.parse_args(argv)
    n, duration = (100, 2.0) if args.quick else (1000, 10.0)
    steps = int(round(duration / DT))
    n_ref = 3 if args.quick else 10
    mem_n = 2000 if args.quick else args.memory_vehicles
    rep = args.repeats

    print(f"work: {n} vehicles x {duration:g} s at 1 kHz, class C at 35 km/h, FSLQR, noisy "
          f"sensors, sampled masses; best of {rep}; {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f}", flush=True)
    if args.fullcar:
        full, full_pc, states, full_samples, paired = bench_fullcar(n // 4, steps, rep,
                                                                   n_ref)
        print(f"full car, four-wheel {FULLCAR_CONTROLLER}, {states} states, class C at "
              f"100 km/h: suspensim "
              f"{full:.4g} steps/s, python-control {full_pc:.4g} steps/s "
              f"({full / full_pc:.0f}x); RMS at the samples {full_samples:.4g} steps/s "
              f"({full_samples / full_pc:.0f}x); each repeat's pair of runs "
              + ", ".join(f"{r:.0f}x" for r in paired))
        print(json.dumps({"fullcar_steps_per_s": full,
                          "fullcar_python_control_steps_per_s": full_pc,
                          "fullcar_samples_steps_per_s": full_samples,
                          "fullcar_paired_ratios": paired,
                          "load_average": os.getloadavg()[0]}))
        return
    if args.instants:
        simulate(make_controller("fslqr", PAPER_VEHICLE), ROAD, duration=0.1, samples=2)
        # interleaved, so that both see the same load of the shared machine
        rates = {"continuous": 0.0, "samples": 0.0}
        for _ in range(rep):
            for instant in rates:
                rates[instant] = max(rates[instant], bench_suspensim(n, steps, 1,
                                                                     instant=instant))
        for instant, rate in rates.items():
            print(f"suspensim, streamed, RMS {instant:10s} {rate:12.4g} steps/s")
        print(json.dumps({"suspensim_steps_per_s": rates["continuous"],
                          "suspensim_samples_steps_per_s": rates["samples"],
                          "load_average": os.getloadavg()[0]}))
        return

    # start-up: a fresh process with an empty on-disk cache (it compiles), then another
    # with the cache the first wrote (not the checkout's, which may be empty or stale)
    with tempfile.TemporaryDirectory() as cache:
        cold = child(2, 0.1, env={"NUMBA_CACHE_DIR": cache})
        warm = child(2, 0.1, env={"NUMBA_CACHE_DIR": cache})
    simulate(make_controller("fslqr", PAPER_VEHICLE), ROAD, duration=0.1, samples=2)
    ours = bench_suspensim(n, steps, rep)
    ours_samples = bench_suspensim(n, steps, rep, instant="samples")
    ours_series = bench_suspensim(n, steps, rep, record="series")
    ours_limit = bench_suspensim(n, steps, rep, actuator=Actuator(force_limit=1500.0))
    ours_lag = bench_suspensim(n, steps, rep, actuator=Actuator(bandwidth_hz=10.0))
    ours_comfort = bench_suspensim(n, steps, rep, comfort=True)
    floor_draws, floor_gens = bench_rng_floor(n, steps, rep)
    cars = reference_inputs(n_ref, steps)
    pc = bench_python_control(cars, steps, max(1, rep - 1))
    sp = bench_scipy(cars, steps, max(1, rep - 1))
    single, single_assembly = bench_single_run(max(rep, 5))
    vehicles = [n // 8, n // 4, n // 2, n]
    durations = [duration / 8, duration / 4, duration / 2, duration]
    tv, td = bench_scaling(vehicles, durations, n // 4, duration, rep)
    mem = child(mem_n, duration)
    full, full_pc, full_states, full_samples, full_paired = bench_fullcar(n // 4, steps, rep,
                                                                     n_ref)

    av, bv, r2v = linear_fit(vehicles, tv)
    ad, bd, r2d = linear_fit(durations, td)
    rows = [
        ("suspensim, streamed RMS/peak", ours, "continuous-time RMS (default)"),
        ("suspensim, RMS at the samples", ours_samples, "instant='samples'"),
        ("suspensim, full time series", ours_series, ""),
        ("suspensim, 1500 N force limit", ours_limit, "streamed, clipped in the kernel"),
        ("suspensim, 10 Hz actuator lag", ours_lag, "streamed, one more state"),
        ("suspensim, ISO 2631-1 comfort", ours_comfort, "streamed, 8 Wk states, VDV sum"),
        ("NumPy RNG floor, draws only", floor_draws, "the same normals, 1 thread"),
        ("NumPy RNG floor, with Generators", floor_gens, "incl. 3 Generators per car"),
        ("python-control forced_response", pc, f"{n_ref} cars, scaled"),
        ("scipy.signal.dlsim", sp, f"{n_ref} cars, scaled"),
        (f"suspensim, full car, 4-wheel {FULLCAR_CONTROLLER}", full,
         f"{n // 4} cars, {full_states} states"),
        ("suspensim, full car, at the samples", full_samples, "instant='samples'"),
        ("python-control, the same full car", full_pc, f"{n_ref} cars, scaled"),
    ]
    print(f"\n{'method':36s} {'steps/s':>12s} {'vs suspensim':>13s}  note")
    for name, rate, note in rows:
        print(f"{name:36s} {rate:12.4g} {ours / rate:12.1f}x  {note}")
    print(f"\nsuspensim / RNG floor (draws only): {ours / floor_draws:.2f}")
    print(f"suspensim / python-control: {ours / pc:.0f}x; / scipy dlsim: {ours / sp:.0f}x")
    print(f"one vehicle, 10 s, passive+lqr+fslqr+pid (series, warm): {single:.2f} ms "
          f"({single_assembly:.2f} ms of it assembling the closed loops)")
    print(f"start-up, fresh process: import {warm['import_s']:.2f} s; first call "
          f"{warm['run_s']:.2f} s with the on-disk cache, {cold['run_s']:.2f} s compiling")
    print(f"streamed statistics, {mem_n} vehicles x {duration:g} s: "
          f"peak RSS {mem['peak_rss_mib']:.0f} MiB, {mem['run_s']:.1f} s "
          f"({mem_n * steps / mem['run_s']:.4g} steps/s)")
    print(f"cost vs vehicles ({vehicles}, {duration:g} s): t = {av * 1e3:.1f} ms + "
          f"{bv * 1e6:.1f} us/vehicle, R^2 = {r2v:.5f}")
    print(f"cost vs duration ({durations} s, {n // 4} vehicles): t = {ad * 1e3:.1f} ms + "
          f"{bd * 1e3:.1f} ms/s, R^2 = {r2d:.5f}")
    print(json.dumps({
        "suspensim_steps_per_s": ours,
        "suspensim_samples_steps_per_s": ours_samples,
        "python_control_steps_per_s": pc,
        "scipy_lsim_steps_per_s": sp,
        "rng_floor_steps_per_s": floor_draws,
        "single_run_ms": single,
        "single_run_assembly_ms": single_assembly,
        "suspensim_force_limit_steps_per_s": ours_limit,
        "suspensim_actuator_lag_steps_per_s": ours_lag,
        "suspensim_comfort_steps_per_s": ours_comfort,
        "peak_rss_mib_100k": mem["peak_rss_mib"],
        "suspensim_series_steps_per_s": ours_series,
        "rng_floor_with_generators_steps_per_s": floor_gens,
        "ratio_to_rng_floor": ours / floor_draws,
        "memory_run_vehicles": mem_n,
        "memory_run_s": mem["run_s"],
        "jit_first_call_cached_s": warm["run_s"],
        "jit_first_call_compile_s": cold["run_s"],
        "import_s": warm["import_s"],
        "fit_vehicles_r2": r2v,
        "fit_duration_r2": r2d,
        "load_average": os.getloadavg()[0],
        "max_rss_mib_benchmark": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "fullcar_steps_per_s": full,
        "fullcar_python_control_steps_per_s": full_pc,
        "fullcar_samples_steps_per_s": full_samples,
        "fullcar_paired_ratios": full_paired,
    }))


if __name__ == "__main__":
    main()
