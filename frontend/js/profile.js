// The athlete profile's keys as the page shows them: what each is, its unit, its digits.
// The values and their ranges are the API's (backend/pacinglab/ranges.py).

export const PROFILE_KEYS = [
  { key: "cp_w", label: "Critical power (CP)", unit: "W", digits: 0 },
  { key: "awc_j", label: "Anaerobic work capacity (AWC)", unit: "J", digits: 0 },
  { key: "alpha_per_s", label: "Power-limit slope (alpha)", unit: "1/s", digits: 4 },
  { key: "recovery_a", label: "Recovery slope (a)", unit: "", digits: 4 },
  { key: "recovery_b_w", label: "Recovery offset (b)", unit: "W", digits: 1 },
  {
    key: "p_get_w",
    label: "Power at the gas exchange threshold (P_GET)",
    unit: "W",
    digits: 0,
    hint: "From a ramp test with gas exchange; below CP.",
  },
  { key: "mass_kg", label: "Rider mass", unit: "kg", digits: 1 },
  { key: "bike_mass_kg", label: "Bike mass", unit: "kg", digits: 1 },
  { key: "cda_m2", label: "Drag area (CdA)", unit: "m²", digits: 3 },
  { key: "crr", label: "Rolling resistance (Crr)", unit: "", digits: 4 },
];

// Where a profile value came from (the history's `source`): typed in, a lab test's fit, or
// never given (the profile's default).
export const SOURCE_TEXT = {
  manual: "entered by hand",
  lab_test: "lab test",
  default: "default",
};

export function labelOf(key) {
  const entry = PROFILE_KEYS.find((item) => item.key === key);
  return entry ? entry.label : key;
}
