"""cgda-gym: Continuous Goal-Directed Actions.

Generalize demonstrations of an action into one feature trajectory, recognize
actions by their dynamic-time-warping discrepancy D, and (in later releases)
execute them on a simulated robot through the ``CGDA-v0`` Gymnasium
environment.

Importing the package is cheap: the compiled DTW kernels (numba) load on the
first discrepancy, plotting (matplotlib) on the first plot.
"""

from .dtw import discrepancy, discrepancy_batch, dtw_cost
from .generalization import Generalization, generalize
from .recognition import ConfusionTable, FeatureScaler, confusion_table, leave_one_out, recognize
from .trajectory import FeatureTrajectory, TrajectoryError

__version__ = "0.1.0"

__all__ = [
    "FeatureTrajectory", "TrajectoryError",
    "Generalization", "generalize",
    "discrepancy", "discrepancy_batch", "dtw_cost",
    "recognize", "confusion_table", "leave_one_out", "ConfusionTable", "FeatureScaler",
]
