import { all, api } from "../api.js";
import { h, link, loading, show } from "../dom.js";
import { button, onSubmit, select } from "../forms.js";
import { duration, when } from "../format.js";
import { draw, elevationRange, elevationTraces } from "../plot.js";
import { fact } from "./courses.js";
import { quantity, statusTag } from "./parts.js";

const POLL_MS = 1000;

// The optimal control's modes (the paper's Eq. 34), as the legend names them.
const MODES = [
  ["max", "At the power limit (CP + alpha·w)", "#b2182b"],
  ["singular", "Constant speed (singular)", "#1d70b8"],
  ["cp", "At CP", "#00703c"],
  ["coast", "Coasting (0 W)", "#b1b4b6"],
  ["recover", "Recovering (below CP)", "#f47738"],
];

// A solve: its progress while it runs, then the plan drawn against the course.
export async function solvePage({ id }) {
  show("Solve", h("h1", null, `Solve ${id}`), loading("the solve"));
  let solve = await api(`/solves/${id}`);
  const [athlete, course] = await Promise.all([
    api(`/athletes/${solve.athlete_id}`),
    api(`/courses/${solve.course_id}`),
  ]);
  const heading = [
    h("p", { class: "breadcrumbs" }, link("/", "Home"), " › ", link(`/athletes/${athlete.id}`, athlete.name), ` › Solve ${id}`),
    h("h1", null, `${athlete.name} on ${course.name}`),
  ];
  while (solve.status === "queued" || solve.status === "running") {
    show(`Solve ${id}`, heading, progress(solve));
    await new Promise((resolve) => setTimeout(resolve, POLL_MS));
    solve = await api(`/solves/${id}`);
  }
  if (solve.status === "failed") {
    show(`Solve ${id}`, heading, statusTag(solve.status), h("p", { class: "problem-detail" }, solve.error));
    return;
  }
  const result = solve.result;
  const chart = h("div", { class: "chart chart-stack", role: "img", "aria-label": "Elevation, power, speed and W' balance against distance" });
  show(
    `Solve ${id}`,
    heading,
    h(
      "dl",
      { class: "facts" },
      fact("Finish time", h("span", { class: "number finish-time" }, duration(result.total_time_s))),
      fact("W' left at the finish", quantity(result.w_j[result.w_j.length - 1] / 1000, "kJ", 1)),
      fact("Preset", result.preset),
      fact("Solved", when(solve.finished_at)),
    ),
    h("h2", null, "The plan"),
    chart,
  );
  await draw(chart, planTraces(result, course), stackedLayout(course));
}

function progress(solve) {
  const percent = Math.round(100 * solve.progress);
  return h(
    "div",
    { class: "solve-progress" },
    h("p", null, statusTag(solve.status), ` ${solve.status === "queued" ? "waiting for a worker" : `${percent} % solved`}`),
    h("progress", { class: "progress", max: "100", value: String(percent), "aria-label": "Solve progress" }),
  );
}

function planTraces(result, course) {
  const km = result.distance_m.map((d) => d / 1000);
  const line = (y, x, yaxis, name, color, unit, digits) => ({
    x,
    y,
    yaxis,
    type: "scatter",
    mode: "lines",
    line: { color, width: 2, shape: yaxis === "y2" ? "hv" : "linear" },
    name,
    hovertemplate: `%{y:.${digits}f} ${unit}<extra>${name}</extra>`,
  });
  const modeBars = MODES.map(([mode, label, color]) => {
    const x = [];
    const widths = [];
    result.mode.forEach((m, i) => {
      if (m !== mode) return;
      x.push((km[i] + km[i + 1]) / 2);
      widths.push(km[i + 1] - km[i]);
    });
    return {
      x,
      y: x.map(() => 1),
      width: widths,
      yaxis: "y5",
      type: "bar",
      name: label,
      marker: { color, line: { width: 0 } },
      hoverinfo: "skip",
      visible: x.length ? true : "legendonly",
    };
  });
  return [
    ...elevationTraces(course.distance_m, course.elevation_m, { yaxis: "y", showscale: false }),
    line([...result.power_w, result.power_w[result.power_w.length - 1]], km, "y2", "Optimal power", "#b2182b", "W", 0),
    line(result.speed_mps.map((v) => v * 3.6), km, "y3", "Speed", "#1d70b8", "km/h", 1),
    line(result.w_j.map((w) => w / 1000), km, "y4", "W' balance", "#4c2c92", "kJ", 2),
    ...modeBars.map((bar) => ({ ...bar, legendgroup: "mode" })),
  ].map((trace) => ({ ...trace, xaxis: "x" }));
}

function stackedLayout(course) {
  const axis = (title, domain) => ({ title: { text: title }, domain, zeroline: false, fixedrange: true });
  return {
    height: 760,
    barmode: "overlay",
    bargap: 0,
    showlegend: true,
    legend: { orientation: "h", y: -0.1 },
    margin: { l: 60, r: 20, t: 10, b: 70 },
    xaxis: { title: { text: "Distance (km)" }, anchor: "y5", showspikes: true, spikemode: "across", spikethickness: 1 },
    yaxis: { ...axis("Elevation (m)", [0.8, 1]), range: elevationRange(course.elevation_m) },
    yaxis2: axis("Power (W)", [0.55, 0.78]),
    yaxis3: axis("Speed (km/h)", [0.3, 0.53]),
    yaxis4: axis("W' (kJ)", [0.08, 0.28]),
    yaxis5: { domain: [0, 0.05], showticklabels: false, fixedrange: true, range: [0, 1], title: { text: "Mode" } },
  };
}

const PRESETS = [
  ["default", "Default (100 m steps)"],
  ["paper", "Paper (the paper's grid)"],
  ["fine", "Fine (slower, closer)"],
];

export async function newSolvePage() {
  show("New solve", h("h1", null, "New solve"), loading("athletes and courses"));
  const [athletes, courses] = await Promise.all([all("/athletes"), all("/courses")]);
  const form = h(
    "form",
    { class: "form narrow" },
    select({ name: "athlete_id", label: "Athlete", options: athletes.map((a) => [String(a.id), a.name]) }),
    select({ name: "course_id", label: "Course", options: courses.map((c) => [String(c.id), c.name]) }),
    select({ name: "preset", label: "Preset", options: PRESETS, value: "default" }),
    button("Start the solve"),
  );
  onSubmit(form, async (data) => {
    const solve = await api("/solves", {
      method: "POST",
      json: {
        athlete_id: Number(data.get("athlete_id")),
        course_id: Number(data.get("course_id")),
        options: { preset: data.get("preset") },
      },
    });
    window.location.assign(`/solves/${solve.id}`);
  });
  show(
    "New solve",
    h("h1", null, "New solve"),
    athletes.length && courses.length
      ? form
      : h("p", { class: "empty" }, "A solve needs an athlete and a course: add them on ", link("/", "your home page"), " first."),
  );
}
