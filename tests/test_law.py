"""The discrete law's shapes: the quarter car's, and a whole car's that names what it reads."""

import numpy as np
import pytest

from suspensim import SuspensionError
from suspensim.law import DiscreteLaw


def test_quarter_car_law_keeps_its_shapes():
    law = DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                      np.ones((1, 4)), "state", 1e-3)
    assert law.reads is None and law.n_forces == 1 and law.Dc.shape == (1, 4)
    with pytest.raises(SuspensionError, match="Dc"):
        DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                    np.ones((2, 2)), "sensors", 1e-3)


def test_whole_car_law_commands_one_force_per_corner_from_named_signals():
    reads = ("travel_measured_f", "travel_measured_r", "acc_measured_f", "acc_measured_r")
    # a law that remembers its last two forces: c[k+1] = u[k]
    Dc = np.arange(8.0).reshape(2, 4)
    law = DiscreteLaw(np.eye(2), Dc, np.eye(2), Dc, "sensors", 1e-3, reads=list(reads))
    assert law.reads == reads and law.n_forces == 2 and law.n_states == 2
    assert law.Cc.shape == (2, 2) and law.Bc.shape == (2, 4)
    with pytest.raises(SuspensionError, match="Dc"):
        DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((2, 0)), Dc, "sensors",
                    1e-3, reads=reads[:3])
    with pytest.raises(SuspensionError) as err:
        DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((2, 0)), np.zeros((2, 0)),
                    "sensors", 1e-3, reads=())
    assert err.value.argument == "reads"
