"""The compiled per-frame functions loaded from numba's on-disk cache while the run's start decodes
its sample of the recording in another thread (:mod:`sss.io.prefetch`; decoding releases the GIL,
and loading the first compiled function initialises numba's target, about half a second)."""
from __future__ import annotations

import numpy as np


def warm_compiled() -> None:
    """Call each compiled function of a frame once on a tiny body, with the argument types a run
    gives them, so that their cached machine code is loaded (the numbers are thrown away)."""
    from .. import backtrack as bt
    from ..curve import resample
    from ..fields import distance_field, extend_outside, travel_time
    from ..endpoints import argmax_in_disc

    mask = np.zeros((9, 12), bool)
    mask[2:7, 1:11] = True
    D = distance_field(mask)
    T = travel_time(mask, D, (2.0, 4.0), 1.0)
    T_out = extend_outside(T, mask)
    argmax_in_disc(T, mask, (8.0, 4.0), 3.0)
    bt.descend(T_out, 9.0, 4.0, 2.0, 4.0, 0.5, 1.0, 50, 5)
    bt._bilinear(D, 5.0, 4.0)
    resample(np.array([[1.0, 4.0], [4.0, 4.2], [7.0, 4.0], [10.0, 3.9]]), 20)
