"""The minimum-time pacing problem (the paper's Eq. 11-12) solved by dynamic programming over
(velocity, remaining energy) on distance (Eq. 37-40), with Numba kernels."""
