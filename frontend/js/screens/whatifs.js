import { api } from "../api.js";
import { h, table } from "../dom.js";
import { button, field, onSubmit } from "../forms.js";
import { duration, number } from "../format.js";
import { isUnderWay, poll } from "../poll.js";
import { PROFILE_KEYS } from "../profile.js";
import { statusTag } from "./parts.js";

// The what-if keys that are not profile keys (backend/pacinglab/solver/sensitivity.py), as the
// profile's own are shown (profile.js): what each is and its unit.
const OTHER_KEYS = [
  { key: "headwind_mps", label: "Headwind", unit: "m/s" },
  { key: "air_density_kg_m3", label: "Air density", unit: "kg/m³" },
  { key: "drivetrain_efficiency", label: "Drivetrain efficiency", unit: "" },
];

function described(key) {
  return [...PROFILE_KEYS, ...OTHER_KEYS].find((entry) => entry.key === key) || { key, label: key, unit: "" };
}

// What small changes are worth (the coach, on a done solve's page): the what-if table of the
// solve's athlete, course and options (`POST /solves/whatif`), its rows as they are solved,
// then the seconds each change gains or loses. The API computes; this only asks and draws.
export function whatIfSection(solve) {
  const area = h("div", { class: "whatif-result", "aria-live": "polite" });
  const form = h(
    "form",
    { class: "form narrow whatif-form" },
    field({
      name: "vary",
      label: "Changes (optional)",
      hint: "KEY=CHANGE, separated by commas: cda_m2=-2%, mass_kg=-1, headwind_mps=+1. Empty: 2 % either way of CdA, mass, CP, AWC, Crr and air density, and 1 m/s of headwind.",
    }),
    button("Run the what-ifs", { class: "button button-secondary" }),
  );
  onSubmit(form, async (data) => {
    const vary = String(data.get("vary") || "").split(",").map((text) => text.trim()).filter(Boolean);
    const run = await api("/solves/whatif", {
      method: "POST",
      json: { athlete_id: solve.athlete_id, course_id: solve.course_id, options: solve.options, ...(vary.length ? { vary } : {}) },
    });
    await follow(area, run);
  });
  return h(
    "section",
    { class: "whatifs" },
    h("h2", null, "What-ifs"),
    h("p", { class: "hint" }, "How many seconds small changes of the athlete or the day are worth on this course, each solved as its own optimal plan with this solve's options."),
    form,
    area,
  );
}

// Poll the run until it has finished, showing its rows solved, then its table.
async function follow(area, run) {
  const state = h("p", { class: "whatif-state" });
  const bar = h("progress", { class: "progress", max: String(run.rows_total + 1), "aria-label": "What-if progress" });
  area.replaceChildren(state, bar);
  const shown = (answer) => {
    state.replaceChildren(statusTag(answer.status), ` ${answer.status === "queued" ? "waiting for a worker" : `${answer.rows_done} of ${answer.rows_total} rows solved`}`);
    bar.value = answer.status === "queued" ? 0 : answer.rows_done + 1;
  };
  if (isUnderWay(run)) shown(run);
  run = await poll(run, { read: () => api(`/solves/whatif/${run.id}`), going: isUnderWay, shown: (answer) => isUnderWay(answer) && shown(answer) });
  if (run.status !== "done") {
    area.replaceChildren(statusTag(run.status), h("p", { class: "problem-detail" }, run.error || "The what-ifs were cancelled."));
    return;
  }
  const { result } = run;
  const rows = table(
    null,
    ["Parameter", "Change", "Value", "Time", "Gain/loss"],
    result.rows.map((row) => {
      const { label, unit } = described(row.parameter);
      const value = Number(row.value.toPrecision(5)).toString();
      return [
      h("span", { class: "whatif-parameter" }, label, h("br"), h("small", { class: "hint whatif-key" }, row.parameter)),
      h("span", { class: "number" }, row.change),
      h("span", { class: "number" }, unit ? `${value} ${unit}` : value),
      h("span", { class: "number" }, duration(row.total_time_s)),
      h("span", { class: "number whatif-delta" }, `${row.delta_s > 0 ? "+" : row.delta_s < 0 ? "−" : ""}${number(Math.abs(row.delta_s), 1)} s`),
      ];
    }),
  );
  rows.querySelector("table").classList.add("whatif-table");
  area.replaceChildren(
    h("p", null, "Base: ", h("span", { class: "number whatif-base" }, duration(result.base_time_s)), ` (${number(result.base_time_s, 1)} s).`),
    rows,
    result.worth.length ? h("ul", { class: "whatif-worth" }, result.worth.map((line) => h("li", null, line))) : null,
  );
}
