// A solve's page: its progress while it runs (a Cancel button for the coach), then the plan
// against the course: the facts, downloads, the strategies side by side, the charts
// (solvecharts.js), the per-km table and, with a ride chosen, the ride against the plan
// (comparison.js).

import { actionButton, refusalArea } from "../actions.js";
import { all, api, API } from "../api.js";
import { h, link, loading, show } from "../dom.js";
import { select } from "../forms.js";
import { duration, kmMark, number, when, withUnit } from "../format.js";
import { isUnderWay, poll } from "../poll.js";
import { drawRideCharts, rideSections } from "./comparison.js";
import { fact } from "./courses.js";
import { planEditor } from "./planeditor.js";
import { quantity, statusTag } from "./parts.js";
import { rerunChanges, rerunControl } from "./reruns.js";
import { capsShown, drawPlan, insightsKey, planCostCurve, speedLimitsSummary, windSummary } from "./solvecharts.js";
import { whatIfSection } from "./whatifs.js";

// A solve: its progress while it runs (and, for the coach, a Cancel button), then the plan
// drawn against the course.
export async function solvePage({ user, id }) {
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
  const isCoach = user.role === "coach";
  if (isUnderWay(solve)) {
    const tracker = progress(solve);
    show(`Solve ${id}`, heading, tracker, isCoach ? cancelControl(id) : null);
    solve = await poll(solve, { read: () => api(`/solves/${id}`), going: isUnderWay, shown: (answer) => showProgress(tracker, answer) });
  }
  if (solve.status === "cancelled") {
    show(
      `Solve ${id}`,
      heading,
      statusTag(solve.status),
      h("p", null, `This solve was cancelled before it finished (${when(solve.finished_at)}), so it has no plan. `, link(`/solves/new?athlete_id=${solve.athlete_id}&course_id=${solve.course_id}`, "Start a new solve"), "."),
      isCoach ? deleteControl(solve) : null,
    );
    return;
  }
  if (solve.status === "failed") {
    show(`Solve ${id}`, heading, statusTag(solve.status), h("p", { class: "problem-detail" }, solve.error), isCoach ? deleteControl(solve) : null);
    return;
  }
  const result = solve.result;
  const rides = (await all(`/tests?athlete_id=${athlete.id}`)).filter((t) => t.kind === "ride");
  const analysis = h("div", { class: "strategies" }, loading("the strategies"));
  const rideChoice = select({
    name: "ride_test_id",
    label: "Self-paced ride to compare",
    hint: rides.length ? "One of the athlete's uploaded rides of this course." : "Upload a ride on the athlete's page (Test kind: ride) to compare it here.",
    options: [["", "None"], ...rides.map((t) => [String(t.id), `${t.filename} (${when(t.created_at)})`])],
    value: "",
  });
  const costCurve = planCostCurve(solve);
  const choice = rideChoice.querySelector("select");
  choice.addEventListener("change", () => drawAnalysis(analysis, solve, course, choice.value, rideChoice));
  show(
    `Solve ${id}`,
    heading,
    h(
      "dl",
      { class: "facts" },
      fact("Finish time", finishFacts(result)),
      fact("W' left at the finish", quantity(result.w_j[result.w_j.length - 1] / 1000, "kJ", 1)),
      fact("Preset", result.preset),
      solve.race_date ? fact("Race day", raceDay(solve.race_date)) : null,
      fact("Solved", when(solve.finished_at)),
    ),
    solve.rerun_of_solve_id ? rerunChanges(solve) : null,
    planDownloads(solve, course),
    costCurve,
    isCoach ? planEditor(solve) : null,
    h("form", { class: "form narrow", onsubmit: (event) => event.preventDefault() }, rideChoice),
    analysis,
    isCoach ? whatIfSection(solve) : null,
    isCoach ? rerunControl(solve) : null,
    isCoach ? deleteControl(solve) : null,
  );
  await drawAnalysis(analysis, solve, course, "", rideChoice);
}

// The finish, its band at ±1σ (the calibration's standard errors and the rider's stated
// uncertainties) and, for a re-plan, which clock it is on.
function finishFacts(result) {
  const start = result.start || {};
  const band = result.finish_band_s;
  const replan = start.distance_m > 0;
  const elapsed = start.elapsed_s || 0;
  return [
    h("span", { class: "number finish-time" }, duration(result.total_time_s)),
    band ? h("span", { class: "number finish-band", title: "±1σ from the calibration's standard errors and the rider's stated uncertainties" }, ` (${duration(band[0])}–${duration(band[1])})`) : null,
    replan
      ? h("span", { class: "finish-clock" }, ` from km ${number(start.distance_m / 1000, 1)}` + (elapsed > 0 ? `; ${duration(elapsed + result.total_time_s)} from the course start` : ""))
      : null,
  ];
}

// The plan in each of the solve's formats; those that draw the route (`needs_positions`) only
// where the course has positions, else shown without a link, and why.
function planDownloads(solve, course) {
  const positioned = Boolean(course.latitude_deg && course.longitude_deg);
  const unavailable = solve.plan_formats.filter((f) => f.needs_positions && !positioned);
  return h(
    "div",
    { class: "downloads" },
    h("p", null, "Download the plan, in the file your device takes:"),
    h(
      "ul",
      { class: "download-list" },
      solve.plan_formats.map((f) =>
        h(
          "li",
          null,
          unavailable.includes(f)
            ? h("span", { class: "download-unavailable", "aria-disabled": "true", "data-format": f.format }, `${f.label} (unavailable)`)
            : h("a", { href: `${API}/solves/${solve.id}/plan?format=${encodeURIComponent(f.format)}`, download: "", type: f.media_type, class: "download" }, f.label),
          f.devices ? h("span", { class: "download-devices" }, ` — ${f.devices}`) : null,
        ),
      ),
    ),
    unavailable.length
      ? h(
          "p",
          { class: "hint" },
          `${unavailable.map((f) => f.label).join(" and ")} draw the route, and this course has no positions: it came from distances and elevations. `,
          "Upload the course as a GPX, TCX, FIT or GeoJSON file with positions for them.",
        )
      : null,
  );
}

// A race date (YYYY-MM-DD) in words, in the reader's language: "Sunday 21 July 2024".
function raceDay(isoDate) {
  const [year, month, day] = isoDate.split("-").map(Number);
  const date = new Date(Date.UTC(year, month - 1, day));
  return date.toLocaleDateString(undefined, { weekday: "long", day: "numeric", month: "long", year: "numeric", timeZone: "UTC" });
}

// The strategies side by side, the charts, the per-km table and, with a ride, its time lost.
// A later choice of ride supersedes an analysis still loading or drawing: each call draws only
// into the view it rendered, and stops once another call has begun.
async function drawAnalysis(area, solve, course, rideId, rideChoice) {
  const turn = (area.analysisTurn = (area.analysisTurn || 0) + 1);
  const superseded = () => area.analysisTurn !== turn;
  area.replaceChildren(loading(rideId ? "the ride and the strategies" : "the strategies"));
  const group = rideChoice.querySelector(".error-message");
  group.hidden = true;
  rideChoice.classList.remove("form-group-error");
  const query = rideId ? `?ride_test_id=${rideId}` : "";
  let strategies;
  let comparison = null;
  try {
    [strategies, comparison] = await Promise.all([
      api(`/solves/${solve.id}/strategies${query}`),
      rideId ? api(`/solves/${solve.id}/compare${query}`) : null,
    ]);
  } catch (error) {
    if (superseded()) return undefined;
    if (!("status" in error) || !rideId) throw error;
    rideChoice.classList.add("form-group-error");
    group.hidden = false;
    group.textContent = error.detail;
    return drawAnalysis(area, solve, course, "", rideChoice);
  }
  if (superseded()) return undefined;
  const insights = solve.result.insights || null;
  const chart = h("div", {
    class: insights ? "chart chart-stack chart-stack-insights" : "chart chart-stack",
    role: "img",
    "aria-label": `Elevation${insights ? ", where watts matter most" : ""}, power, speed, W' balance and mode against distance`,
  });
  const view = h(
    "div",
    null,
    h("h2", null, "Strategies side by side"),
    strategyTable(strategies),
    strategies.strategies.flatMap((s) => s.warnings).map((warning) => h("p", { class: "warning-text", role: "note" }, warning)),
    strategies.notes.map((note) => h("p", { class: "hint" }, note)),
    h("h2", null, "The plan"),
    insights ? insightsKey(insights, solve.result.distance_m[solve.result.distance_m.length - 1] / 1000) : null,
    solve.result.wind ? windSummary(solve.result.wind) : null,
    solve.result.speed_limits ? speedLimitsSummary(solve.result.speed_limits, capsShown(solve.result)) : null,
    chart,
    h("h2", null, "Kilometre by kilometre"),
    kmTable(strategies.km_splits),
    comparison ? rideSections(comparison) : null,
  );
  area.replaceChildren(view);
  await drawPlan(chart, solve.result, course, strategies);
  if (comparison && !superseded()) await drawRideCharts(view, comparison, superseded);
  return undefined;
}

function strategyTable(document) {
  const [optimal] = document.strategies;
  const rows = [
    ["Finish time", (s) => h("span", { class: "number" }, duration(s.total_time_s))],
    ["Behind the optimum", (s) => (s === optimal ? "–" : `${number(s.total_time_s - optimal.total_time_s, 0)} s`)],
    ["Average power", (s) => withUnit(s.average_power_w, "W")],
    ["Normalised power", (s) => withUnit(s.normalised_power_w, "W")],
    ["W' left at the finish", (s) => (s.w_finish_j === null ? "–" : withUnit(s.w_finish_j / 1000, "kJ", 1))],
  ];
  return h(
    "div",
    { class: "table-scroll" },
    h(
      "table",
      { class: "strategy-table" },
      h("thead", null, h("tr", null, h("td", null), document.strategies.map((s) => h("th", { scope: "col" }, s.label)))),
      h(
        "tbody",
        null,
        rows.map(([name, cell]) => h("tr", null, h("th", { scope: "row" }, name), document.strategies.map((s) => h("td", { class: "number" }, cell(s))))),
      ),
    ),
  );
}

// Short names of the modes, for the per-km table.
const MODE_SHORT = { max: "at the limit", singular: "constant speed", cp: "at CP", coast: "coasting", recover: "recovering" };

function kmTable(splits) {
  let from = null;
  return [
    h("p", { class: "hint" }, "The optimal plan at each kilometre: the time and W' there; the split, power and speed since the row before."),
    h(
      "div",
      { class: "table-scroll" },
      h(
        "table",
        { class: "km-table" },
        h("thead", null, h("tr", null, ["Km", "Time", "Split", "Power", "Speed", "W' left", "Modes"].map((text) => h("th", { scope: "col" }, text)))),
        h(
          "tbody",
          null,
          splits.map((row) => {
            const split = row.time_s - (from === null ? 0 : from);
            from = row.time_s;
            return h(
              "tr",
              null,
              h("td", { class: "number" }, kmMark(row.distance_m)),
              h("td", { class: "number" }, duration(row.time_s)),
              h("td", { class: "number" }, duration(split)),
              h("td", { class: "number" }, withUnit(row.mean_power_w, "W")),
              h("td", { class: "number" }, withUnit(row.mean_speed_mps * 3.6, "km/h", 1)),
              h("td", { class: "number" }, withUnit(row.w_j / 1000, "kJ", 1)),
              h("td", null, row.modes.map((m) => MODE_SHORT[m] || m).join(", ")),
            );
          }),
        ),
      ),
    ),
  ];
}

// The progress of a queued or running solve, drawn once and updated in place (so that the
// Cancel button beside it keeps the keyboard focus).
function progress(solve) {
  const tracker = h(
    "div",
    { class: "solve-progress", "aria-live": "polite" },
    h("p", { class: "solve-state" }),
    h("progress", { class: "progress", max: "100", "aria-label": "Solve progress" }),
  );
  showProgress(tracker, solve);
  return tracker;
}

function showProgress(tracker, solve) {
  const percent = Math.round(100 * solve.progress);
  const state = solve.status === "queued" ? "waiting for a worker" : solve.status === "running" ? `${percent} % solved` : "";
  tracker.querySelector(".solve-state").replaceChildren(statusTag(solve.status), ` ${state}`);
  tracker.querySelector("progress").value = percent;
}

// Delete a finished (done, failed or cancelled) solve and its plan, then go home.
function deleteControl(solve) {
  const refused = refusalArea();
  const remove = actionButton("Delete this solve", {
    className: "button button-warning",
    question: `Delete solve ${solve.id}? Its plan goes with it.`,
    refusal: refused,
    once: true,
    run: async () => {
      await api(`/solves/${solve.id}?remove=true`, { method: "DELETE" });
      window.location.assign(`/athletes/${solve.athlete_id}`);
    },
  });
  return h("div", { class: "manage" }, h("h2", null, "Delete"), remove, refused);
}

// Cancel a queued or running solve: the job stops at its next stage and writes no plan.
function cancelControl(id) {
  const refused = refusalArea();
  const cancel = actionButton("Cancel", {
    className: "button button-warning",
    refusal: refused,
    once: true,
    run: async (button) => {
      await api(`/solves/${id}?cancel_only=true`, { method: "DELETE" });
      button.textContent = "Cancelling…";
    },
  });
  return h("div", { class: "solve-cancel" }, cancel, refused);
}
