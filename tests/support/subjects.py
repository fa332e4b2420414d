"""The subjects of the paper and the riders the tests share."""

from pathlib import Path

from pacinglab.physics.parameters import Physiology, Rider

# Table II of the paper: CP (W), AWC (J), a, b (W), alpha (1/s) for the six subjects.
TABLE_II = {
    6: dict(cp_w=269.0, awc_j=12030.0, recovery_a=0.1072, recovery_b_w=237.5, alpha_per_s=0.037),
    9: dict(cp_w=233.0, awc_j=1010.0, recovery_a=0.088, recovery_b_w=204.5, alpha_per_s=0.0356),
    11: dict(cp_w=335.0, awc_j=15092.0, recovery_a=0.0784, recovery_b_w=300.9, alpha_per_s=0.039),
    12: dict(cp_w=217.0, awc_j=5637.0, recovery_a=0.1176, recovery_b_w=196.5, alpha_per_s=0.0458),
    14: dict(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5, alpha_per_s=0.0441),
    16: dict(cp_w=206.0, awc_j=9137.0, recovery_a=0.2051, recovery_b_w=167.5, alpha_per_s=0.0248),
}

SUB_14 = Physiology(**TABLE_II[14])
"""Table II subject 14, the subject of most tests."""

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
"""The solver tests' rider: 70 kg with the bike, CdA 0.3 m², Crr 0.004."""

SHARED_DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
"""The folder of real third-party files, beside the project (the `shared_data` fixture skips
where it is absent)."""
