"""Analysis of skeletal dynamics: information-processing capacity (Fig. 4) and movement (Fig. 2B).

- :mod:`.features`: tangent vectors, sampling every tau_state, random node subsets, effective rank.
- :mod:`.memory`: short-term memory task (logistic read-out, mutual information, capacity).
- :mod:`.reconstruct`: ridge reconstruction of sensor signals, NMSE (eq. 7).
- :mod:`.sweep`: the Fig. 4 sweep over node subsets as tidy tables.
- :mod:`.placement`: where to put k sensors along the body (greedy + swaps on a memory surrogate).
- :mod:`.movement`: relative coordinates, speeds, arm speed correlations, leading arm.

Column meanings and estimator choices: ``docs/analysis.md``.
"""

from .features import effective_rank, random_subsets, sample_every, tangent_features
from .memory import logistic_path, memory_capacity, memory_function, mutual_information
from .movement import (
                       arm_speed,
                       arm_speed_correlation,
                       leading_arm,
                       point_correlation_blocks,
                       relative_coordinates,
                       speed,
)
from .placement import (
                       greedy_placement,
                       memory_scorer,
                       placement_table,
                       position_features,
)
from .reconstruct import nmse, reconstruction_nmse, ridge_path
from .sweep import PAPER_SIZES, SENSORS, sweep

__all__ = [
    "tangent_features", "sample_every", "random_subsets", "effective_rank",
    "memory_function", "memory_capacity", "mutual_information", "logistic_path",
    "reconstruction_nmse", "nmse", "ridge_path", "sweep", "PAPER_SIZES", "SENSORS",
    "relative_coordinates", "speed", "arm_speed", "arm_speed_correlation",
    "point_correlation_blocks", "leading_arm",
    "placement_table", "greedy_placement", "memory_scorer", "position_features",
]
