// A recorded ride against the solve's plan (the API's `compare`): the paper's Fig. 10, time
// lost per kilometre and why, and the plan's segments against the race.

import { h } from "../dom.js";
import { duration, kmMark, number, withUnit } from "../format.js";
import { draw } from "../plot.js";

// The sections of a comparison, their charts still to draw (drawRideCharts).
export function rideSections(comparison) {
  return [lostSection(comparison), comparison.segments && comparison.segments.length ? segmentsSection(comparison) : null];
}

// Draw the charts of rideSections into `view`, unless `superseded()` (another ride chosen).
export async function drawRideCharts(view, comparison, superseded) {
  await draw(view.querySelector(".chart-lost"), lostTraces(comparison), lostLayout());
  const segmentsChart = view.querySelector(".chart-segments");
  if (segmentsChart && !superseded()) await draw(segmentsChart, segmentTraces(comparison), segmentLayout());
}

// The paper's Fig. 10: the time the ride lost against the optimum in each kilometre, and why.
function lostSection(comparison) {
  const behind = comparison.time_difference_s;
  return [
    h("h2", null, "Time lost to the optimum, per kilometre"),
    h(
      "p",
      null,
      `The ride took ${duration(comparison.other_time_s)}, ${number(Math.abs(behind), 0)} s ${behind >= 0 ? "more" : "less"} than the optimal plan's ${duration(comparison.reference_time_s)}.`,
    ),
    comparison.warnings.map((warning) => h("p", { class: "hint" }, warning)),
    fig10Table(comparison),
    h("div", { class: "chart chart-lost", role: "img", "aria-label": "Time lost per kilometre against the optimum" }),
    h(
      "ol",
      { class: "km-reasons" },
      comparison.kms.map((row) =>
        h(
          "li",
          null,
          h(
            "p",
            { class: "km-reason-head" },
            h("strong", null, `Km ${kmMark(row.start_m)}–${kmMark(row.end_m)}`),
            ` · ${row.time_lost_s >= 0 ? "lost" : "gained"} ${number(Math.abs(row.time_lost_s), 1)} s`,
            row.mean_grade === null ? null : ` · ${number(100 * row.mean_grade, 1)} % grade`,
            ` · ${withUnit(row.reference_power_w, "W")} optimal, ${withUnit(row.other_power_w, "W")} ridden`,
          ),
          h("p", { class: "km-reason" }, row.reason),
        ),
      ),
    ),
  ];
}

// The paper's Fig. 10 numbers side by side: time lost per km, how evenly each ride spread its
// power (variability index, coefficient of variation) and the W' left at the finish.
function fig10Table(comparison) {
  const [planned, ridden] = comparison.labels.map((label) => label.charAt(0).toUpperCase() + label.slice(1));
  const pair = (values, format) => (values || []).slice(0, 2).map((value) => (value === null || value === undefined ? "–" : format(value)));
  const rows = [
    ["Time lost per km", "–", comparison.mean_time_lost_per_km_s === null || comparison.mean_time_lost_per_km_s === undefined ? "–" : `${number(comparison.mean_time_lost_per_km_s, 1)} s`],
    ["Variability index (NP ÷ average power)", ...pair(comparison.variability_index, (v) => number(v, 2))],
    ["Power variation (CV of 100 m powers)", ...pair(comparison.power_cv, (v) => `${number(100 * v, 0)} %`)],
    ["W' left at the finish", ...pair(comparison.w_left_j, (v) => withUnit(v / 1000, "kJ", 1))],
  ].filter((row) => row.length === 3);
  return [
    h(
      "table",
      { class: "fig10-table" },
      h("caption", null, comparison.mode === "trainer" ? "The ride against the plan, on the trainer (the ride placed by its own distance)" : "The ride against the plan"),
      h("thead", null, h("tr", null, h("td", null), h("th", { scope: "col" }, planned), h("th", { scope: "col" }, ridden))),
      h("tbody", null, rows.map(([name, a, b]) => h("tr", null, h("th", { scope: "row" }, name), h("td", { class: "number" }, a), h("td", { class: "number" }, b)))),
    ),
  ];
}

// The plan against the race: each segment's target and what was ridden, its planned and ridden
// time, and the seconds gained or lost there.
function segmentsSection(comparison) {
  const rows = comparison.segments;
  const lost = rows.reduce((sum, row) => sum + row.time_lost_s, 0);
  return [
    h("h2", null, "The plan against the race, segment by segment"),
    h(
      "p",
      null,
      `Against the plan's ${rows.length} segments the ride was ${number(Math.abs(lost), 0)} s ${lost >= 0 ? "slower" : "faster"} than the plan's own time.`,
    ),
    h("div", { class: "chart chart-segments", role: "img", "aria-label": "Seconds gained or lost in each segment of the plan" }),
    h(
      "div",
      { class: "table-scroll" },
      h(
        "table",
        { class: "segments-table" },
        h("caption", null, "Each segment: the target and the power ridden, the time planned and ridden"),
        h(
          "thead",
          null,
          h("tr", null, ["Segment", "Km", "Target", "Ridden", "Planned", "Ridden time", "Gained or lost"].map((name) => h("th", { scope: "col" }, name))),
        ),
        h(
          "tbody",
          null,
          rows.map((row) =>
            h(
              "tr",
              null,
              h("th", { scope: "row" }, `${row.number} ${row.cue ? `· ${row.cue}` : ""}`),
              h("td", { class: "number" }, `${kmMark(row.start_m)}–${kmMark(row.end_m)}`),
              h("td", { class: "number" }, withUnit(row.target_w, "W")),
              h("td", { class: "number" }, withUnit(row.ridden_power_w, "W")),
              h("td", { class: "number" }, duration(row.planned_time_s)),
              h("td", { class: "number" }, duration(row.ridden_time_s)),
              h("td", { class: "number" }, `${row.time_lost_s >= 0 ? "lost" : "gained"} ${number(Math.abs(row.time_lost_s), 1)} s`),
            ),
          ),
        ),
      ),
    ),
  ];
}

function segmentTraces(comparison) {
  const rows = comparison.segments;
  return [
    {
      x: rows.map((row) => (row.start_m + row.end_m) / 2000),
      y: rows.map((row) => row.time_lost_s),
      width: rows.map((row) => ((row.end_m - row.start_m) / 1000) * 0.95),
      type: "bar",
      name: "Time lost",
      marker: { color: rows.map((row) => (row.time_lost_s >= 0 ? "#b2182b" : "#00703c")) },
      customdata: rows.map((row) => [row.number, row.target_w, row.ridden_power_w === null ? NaN : row.ridden_power_w]),
      hovertemplate: "Segment %{customdata[0]}: %{y:+.1f} s<br>target %{customdata[1]:.0f} W, ridden %{customdata[2]:.0f} W<extra></extra>",
    },
  ];
}

function segmentLayout() {
  return {
    height: 260,
    margin: { l: 60, r: 20, t: 10, b: 50 },
    xaxis: { title: { text: "Distance (km)" } },
    yaxis: { title: { text: "Lost (+) or gained (−), s" }, zeroline: true },
    showlegend: false,
  };
}

function lostTraces(comparison) {
  return [
    {
      x: comparison.kms.map((km) => (km.start_m + km.end_m) / 2000),
      y: comparison.kms.map((km) => km.time_lost_s),
      width: comparison.kms.map((km) => (km.end_m - km.start_m) / 1000 * 0.9),
      type: "bar",
      name: "Time lost",
      marker: { color: comparison.kms.map((km) => (km.time_lost_s >= 0 ? "#b2182b" : "#00703c")) },
      hovertemplate: "%{y:.1f} s<extra>km %{x:.1f}</extra>",
    },
  ];
}

function lostLayout() {
  return {
    height: 260,
    margin: { l: 60, r: 20, t: 10, b: 50 },
    xaxis: { title: { text: "Distance (km)" } },
    yaxis: { title: { text: "Time lost (s)" }, zeroline: true },
    showlegend: false,
  };
}
