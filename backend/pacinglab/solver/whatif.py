"""`pacinglab.solver.whatif` has moved to `pacinglab.solver.sensitivity`:
this name stays for one release and is the same module."""

import sys
import warnings

from pacinglab.solver import sensitivity as _moved

warnings.warn(
    "pacinglab.solver.whatif has moved to pacinglab.solver.sensitivity; import it from there",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = _moved
