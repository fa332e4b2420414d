"""`pacinglab.plans.protocols` has moved to `pacinglab.plans.lab_workouts`:
this name stays for one release and is the same module."""

import sys
import warnings

from pacinglab.plans import lab_workouts as _moved

warnings.warn(
    "pacinglab.plans.protocols has moved to pacinglab.plans.lab_workouts; import it from there",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = _moved
