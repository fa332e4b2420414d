"""PacingLab: optimal time-trial pacing from calibrated models of fatigue and recovery.

The science follows Ashtiani et al., "Optimal Pacing of a Cyclist in a Time Trial Based on
Experimentally Calibrated Models of Fatigue and Recovery" (the paper).
"""

__version__ = "0.1.0"
