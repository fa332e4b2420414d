// Numbers as people read them, each with its unit. The numbers themselves come from the API.

export function number(value, digits = 0) {
  if (value === null || value === undefined || Number.isNaN(value)) return "–";
  return Number(value).toLocaleString("en-GB", {
    minimumFractionDigits: digits,
    maximumFractionDigits: digits,
  });
}

// A kilometre mark: "3", or "20.35" at a finish between two whole kilometres.
export function kmMark(distanceM) {
  const value = distanceM / 1000;
  return Math.abs(value - Math.round(value)) < 0.005 ? number(value, 0) : number(value, 2);
}

// A small uncertainty to two significant digits: 0.054 W, 0.00031 1/s.
export function significant(value, unit) {
  if (value === null || value === undefined) return "–";
  const rounded = Number(Number(value).toPrecision(2));
  return unit ? `${rounded} ${unit}` : String(rounded);
}

export function withUnit(value, unit, digits = 0) {
  if (value === null || value === undefined) return "–";
  return unit ? `${number(value, digits)} ${unit}` : number(value, digits);
}

// A finish time as h:mm:ss, or m:ss under an hour.
export function duration(seconds) {
  if (seconds === null || seconds === undefined) return "–";
  const total = Math.round(seconds);
  const h = Math.floor(total / 3600);
  const m = Math.floor((total % 3600) / 60);
  const s = String(total % 60).padStart(2, "0");
  return h > 0 ? `${h}:${String(m).padStart(2, "0")}:${s}` : `${m}:${s}`;
}

export function when(iso) {
  if (!iso) return "–";
  const date = new Date(iso);
  return date.toLocaleString("en-GB", { dateStyle: "medium", timeStyle: "short" });
}

export const STATUS_TEXT = {
  queued: "Queued",
  running: "Running",
  done: "Done",
  failed: "Failed",
  cancelled: "Cancelled",
};
