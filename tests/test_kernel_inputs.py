"""The kernel's inputs are the loop's own count; the quarter car's numbers did not move."""

import numpy as np
import pytest

from suspensim import Passive, RandomRoad
from suspensim.actuator import Actuator
from suspensim.controllers import make_controller
from suspensim.roads import Bump
from suspensim.sensors import NO_NOISE
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_VEHICLE

#: Each run's mean RMS and largest peak of every output, (rms, peak), as the three-input
#: kernel gave them. Pinned to 1e-9, not bit for bit: a digest of the bits pinned NumPy's
#: and SciPy's rounding of the day (it moved with numpy 2.4.6 / scipy 1.17.1 while the
#: kernel gave the same numbers as before, side by side), and a wrong input or a lost
#: term moves these by far more than 1e-9.
PINNED = {
    'fslqr_random_lanes': {
        'acc': (0.12622182478049204, 0.33705619569296325),
        'acc_measured': (0.12969604179612235, 0.4219931110244051),
        'acc_weighted': (0.11671056824881497, 0.31113332754505607),
        'dtlc': (0.05783170900370143, 0.18925045419416642),
        'force': (726.698737811287, 1852.4317508304948),
        'road_height': (0.016947762149295695, 0.04138130143102002),
        'swsc': (0.1698741206392845, 0.42555698484146864),
        'travel_measured': (0.016989020932942786, 0.04267350445557297),
    },
    'fslqr_random_narrow': {
        'acc': (0.19185625071936824, 0.48094399960274337),
        'acc_measured': (0.19401210175812156, 0.5480269677961214),
        'dtlc': (0.08948627768223058, 0.2709150849506319),
        'force': (922.7661748080864, 2284.4260705225897),
        'road_height': (0.04078620474249383, 0.08506637043542632),
        'swsc': (0.21425838813942272, 0.5278027980888182),
        'travel_measured': (0.021429897776963983, 0.052887441403825244),
    },
    'lqr_limit': {
        'acc': (1.0493653907302654, 3.2277181479429746),
        'acc_measured': (1.0497442141516133, 3.2798308826660785),
        'dtlc': (0.16785493493534068, 0.6643749054064788),
        'force': (677.725043841233, 800.0000000000005),
        'road_height': (0.06321510399904554, 0.1744385999711906),
        'swsc': (0.3248269852691642, 0.8493926350120139),
        'travel_measured': (0.03248384596054405, 0.08506934345781168),
    },
    'passive_nonoise': {
        'acc': (0.6478957350888827, 1.719946357872769),
        'acc_measured': (0.6478957350888827, 1.719946357872769),
        'dtlc': (0.07085885341606309, 0.2022461165577781),
        'force': (0.0, 0.0),
        'road_height': (0.024391719142413067, 0.05743359159926922),
        'swsc': (0.13952888492501006, 0.36794210030025887),
        'travel_measured': (0.013952888492501009, 0.036794210030025885),
    },
    'pid_bump': {
        'acc': (0.09834046973323403, 0.19331247135780605),
        'acc_measured': (0.10273561923781813, 0.3006498480596194),
        'dtlc': (0.02762099486910854, 0.05502979303737724),
        'force': (1118.2488842297114, 2129.4295177005692),
        'road_height': (0.026892566278787278, 0.04999976201801837),
        'swsc': (0.2588335192155839, 0.4895900778722271),
        'travel_measured': (0.025883636367869188, 0.04912711111571843),
    },
}


def _run(name):
    fs = make_controller("fslqr", PAPER_VEHICLE)
    if name == "fslqr_random_lanes":
        return simulate(fs, RandomRoad("C", 35.0), duration=0.5, samples=11, seed=3,
                        comfort=True)
    if name == "fslqr_random_narrow":
        return simulate(fs, RandomRoad("D", 60.0), duration=0.5, samples=2, seed=4,
                        start="rest")
    if name == "pid_bump":
        return simulate(make_controller("pid", PAPER_VEHICLE), Bump(), duration=0.8,
                        samples=9, seed=5)
    if name == "lqr_limit":
        return simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("E", 35.0),
                        duration=0.5, samples=9, seed=6,
                        actuator=Actuator(force_limit=800.0, bandwidth_hz=30.0))
    return simulate(Passive(), RandomRoad("C", 35.0), duration=0.5, samples=10, seed=7,
                    noise=NO_NOISE, record="stats", warmup=0.1)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_quarter_car_runs_keep_the_three_input_kernels_numbers(name):
    r = _run(name)
    assert sorted(r.rms) == sorted(PINNED[name])
    for k, (rms, peak) in PINNED[name].items():
        assert np.mean(r.rms[k]) == pytest.approx(rms, rel=1e-9, abs=1e-300), k
        assert np.max(r.peak[k]) == pytest.approx(peak, rel=1e-9, abs=1e-300), k
