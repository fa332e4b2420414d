"""Ride physics (the paper's Eq. 6-10): courses, the bicycle's longitudinal dynamics, the
athlete's energy balance, and an accurate forward simulator. Pure NumPy/Numba."""
