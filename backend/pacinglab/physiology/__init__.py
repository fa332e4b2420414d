"""Models of fatigue and recovery (the paper's Sections III-IV, Eq. 1-5): pure NumPy/SciPy."""
