"""The compiled per-frame functions loaded from numba's on-disk cache while the run's start decodes
its sample of the recording in another thread (decoding releases the GIL; loading the first compiled
function initialises numba's target, about half a second): :func:`sample_while_warming`."""
from __future__ import annotations

import threading

import numpy as np


def warm_compiled() -> None:
    """Call each compiled function of a frame once on a tiny body, with the argument types a run
    gives them, so that their cached machine code is loaded (the numbers are thrown away)."""
    from .. import backtrack as bt
    from ..curve import resample
    from ..fields import distance_field, extend_outside, travel_time
    from ..tracking import argmax_in_disc

    mask = np.zeros((9, 12), bool)
    mask[2:7, 1:11] = True
    D = distance_field(mask)
    T = travel_time(mask, D, (2.0, 4.0), 1.0)
    T_out = extend_outside(T, mask)
    argmax_in_disc(T, mask, (8.0, 4.0), 3.0)
    bt.descend(T_out, 9.0, 4.0, 2.0, 4.0, 0.5, 1.0, 50, 5)
    bt._bilinear(D, 5.0, 4.0)
    resample(np.array([[1.0, 4.0], [4.0, 4.2], [7.0, 4.0], [10.0, 3.9]]), 20)


def sample_while_warming(read, *args):
    """``read(*args)`` in a thread while this one loads the compiled functions; its result (its
    exception raised here)."""
    out = {}

    def run():
        try:
            out["value"] = read(*args)
        except BaseException as error:  # noqa: BLE001 - raised in the caller's thread
            out["error"] = error

    thread = threading.Thread(target=run, name="sss-sample", daemon=True)
    thread.start()
    try:
        warm_compiled()
    except Exception:  # noqa: BLE001 - a warm-up only: the run compiles what it needs itself
        pass
    thread.join()
    if "error" in out:
        raise out["error"]
    return out["value"]
