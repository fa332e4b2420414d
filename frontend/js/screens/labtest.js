import { actionButton, refusalArea } from "../actions.js";
import { api } from "../api.js";
import { h, keyValues, link, loading, show } from "../dom.js";
import { draw } from "../plot.js";
import { number, significant, when, withUnit } from "../format.js";
import { isUnderWay, poll } from "../poll.js";
import { PROFILE_KEYS } from "../profile.js";
import { TEST_KINDS } from "./athlete.js";
import { fact } from "./courses.js";
import { quantity, statusTag } from "./parts.js";

const POLL_MS = 500;

// How the page writes each fitted value: AWC in kJ, as coaches say it.
const FITTED = {
  cp_w: ["CP", 1, "W", 0],
  awc_j: ["AWC", 1 / 1000, "kJ", 1],
  alpha_per_s: ["alpha", 1, "1/s", 4],
  recovery_a: ["a", 1, "", 4],
  recovery_b_w: ["b", 1, "W", 1],
};

const QUALITY = {
  r_squared: ["R²", "", 3],
  residual_w: ["RMS residual", "W", 1],
  cp_se_w: ["Standard error of CP", "W", null],
  awc_se_j: ["Standard error of AWC", "J", null],
  alpha_se_per_s: ["Standard error of alpha", "1/s", null],
};

// A lab test: progress while the fit runs, then the fitted values with units, the fit's
// quality and warnings, and applying them to the athlete's profile.
export async function testPage({ user, id }) {
  show("Lab test", h("h1", null, `Test ${id}`), loading("the test"));
  let test = await api(`/tests/${id}`);
  const athlete = await api(`/athletes/${test.athlete_id}`);
  const kind = (TEST_KINDS.find(([value]) => value === test.kind) || [null, test.kind])[1];
  const heading = [
    h("p", { class: "breadcrumbs" }, link("/", "Home"), " › ", link(`/athletes/${athlete.id}`, athlete.name), ` › Test ${id}`),
    h("h1", null, `${kind}: ${test.filename}`),
  ];
  const fitting = (answer) =>
    show(
      `Test ${id}`,
      heading,
      h("p", null, statusTag(answer.status), " fitting the recording…"),
      h("progress", { class: "progress", "aria-label": "Fitting the test" }),
    );
  if (isUnderWay(test)) {
    fitting(test);
    test = await poll(test, { read: () => api(`/tests/${id}`), going: isUnderWay, shown: (answer) => isUnderWay(answer) && fitting(answer), everyMs: POLL_MS });
  }
  const isCoach = user.role === "coach" && athlete.coach_id === user.id;
  const canApply = isCoach && test.fit;
  const applied = h("p", { class: "applied", role: "status" }, test.applied_at ? `Applied to the profile ${when(test.applied_at)}.` : "");
  const notApplied = refusalArea();
  const apply = canApply
    ? actionButton("Apply to profile", {
        refusal: notApplied,
        run: async () => {
          await api(`/tests/${id}/apply`, { method: "POST" });
          applied.textContent = "Applied to the profile. ";
          applied.append(link(`/athletes/${athlete.id}`, `See ${athlete.name}'s profile`));
        },
      })
    : null;
  const figure = figureArea(test);
  const hasQuality = test.quality && Object.values(test.quality).some((value) => value !== null);
  show(
    `Test ${id}`,
    heading,
    keyValues([
      ["Status", statusTag(test.status)],
      ["Uploaded", when(test.created_at)],
      ["Finished", when(test.finished_at)],
    ]),
    test.error ? h("p", { class: "problem-detail" }, test.error) : null,
    test.fit ? h("h2", null, "Fitted values") : null,
    test.fit ? fittedFacts(test.fit) : null,
    test.warnings.length
      ? h("div", { class: "warning-text" }, h("h2", null, "Warnings"), h("ul", null, test.warnings.map((w) => h("li", null, w))))
      : null,
    hasQuality ? h("h2", null, "Fit quality") : null,
    hasQuality ? qualityTable(test.quality) : null,
    apply,
    applied,
    notApplied,
    figure,
    isCoach ? manage(test, athlete) : null,
  );
  if (figure) await draw(figure.querySelector(".chart"), ...figureOf(test));
}

// The paper's Fig. 5 for a 3MT, Fig. 6 for interval tests: the points and the fitted model.
function figureArea(test) {
  const result = test.result || {};
  if (test.kind === "3mt" && result.energy_power) {
    return h(
      "div",
      null,
      h("h2", null, "Energy left against power (the paper's Fig. 5)"),
      h("p", { class: "hint" }, "Each second of the fade from the peak on, and the fitted line P = alpha·w + CP."),
      h("div", { class: "chart chart-fit", role: "img", "aria-label": "Power against energy left, with the fitted line" }),
    );
  }
  const points = result.recovery_fit?.points || [];
  if (test.kind === "interval" && points.length) {
    return h(
      "div",
      null,
      h("h2", null, "Recovery model (the paper's Fig. 6)"),
      h("p", { class: "hint" }, "The adjusted recovery power of the athlete's interval tests at each recovery power, and the fitted line P_adj = a·P + b."),
      h("div", { class: "chart chart-fit", role: "img", "aria-label": "Adjusted recovery power against recovery power, with the fitted line" }),
    );
  }
  return null;
}

function figureOf(test) {
  const layout = (x, y) => ({ height: 360, margin: { l: 60, r: 20, t: 10, b: 50 }, xaxis: { title: { text: x } }, yaxis: { title: { text: y } }, legend: { orientation: "h", y: -0.25 } });
  if (test.kind === "3mt") {
    const points = test.result.energy_power;
    return [
      [
        { x: points.w_j.map((w) => w / 1000), y: points.power_w, type: "scatter", mode: "markers", name: "Each second", marker: { color: "#1d70b8", size: 5 }, hovertemplate: "%{y:.0f} W at %{x:.2f} kJ<extra></extra>" },
        { x: points.line_w_j.map((w) => w / 1000), y: points.line_power_w, type: "scatter", mode: "lines", name: "P = alpha·w + CP", line: { color: "#b2182b", width: 2 }, hoverinfo: "skip" },
      ],
      layout("Energy left w (kJ)", "Power (W)"),
    ];
  }
  const fit = test.result.recovery_fit;
  const powers = fit.points.map((p) => p.recovery_power_w);
  const traces = [
    { x: powers, y: fit.points.map((p) => p.adjusted_power_w), type: "scatter", mode: "markers", name: "Interval tests", marker: { color: "#1d70b8", size: 9 }, text: fit.points.map((p) => `${p.n_tests} test(s)`), hovertemplate: "%{y:.0f} W at %{x:.0f} W, %{text}<extra></extra>" },
  ];
  if (fit.recovery_a !== null && fit.recovery_b_w !== null) {
    const ends = [Math.min(0, ...powers), Math.max(...powers)];
    traces.push({ x: ends, y: ends.map((p) => fit.recovery_a * p + fit.recovery_b_w), type: "scatter", mode: "lines", name: "P_adj = a·P + b", line: { color: "#b2182b", width: 2 }, hoverinfo: "skip" });
  }
  return [traces, layout("Recovery power P (W)", "P_adj (W)")];
}

// Retry a failed test, or delete one (the athlete's coach only).
function manage(test, athlete) {
  const said = refusalArea();
  return h(
    "div",
    { class: "manage" },
    h("h2", null, "Manage this test"),
    test.status === "failed"
      ? actionButton("Retry the analysis", {
          refusal: said,
          once: true,
          run: async () => {
            await api(`/tests/${test.id}/retry`, { method: "POST" });
            window.location.reload();
          },
        })
      : null,
    actionButton("Delete this test", {
      className: "button button-warning",
      question: `Delete ${test.filename}? Values it wrote to the profile stay.`,
      refusal: said,
      once: true,
      run: async () => {
        await api(`/tests/${test.id}`, { method: "DELETE" });
        window.location.assign(`/athletes/${athlete.id}`);
      },
    }),
    said,
  );
}

function fittedFacts(fit) {
  return h(
    "dl",
    { class: "facts fitted" },
    Object.entries(fit).map(([key, value]) => {
      const [label, scale, unit, digits] = FITTED[key] || [PROFILE_KEYS.find((k) => k.key === key)?.label || key, 1, "", 3];
      return fact(label, quantity(value * scale, unit, digits));
    }),
  );
}

function qualityTable(quality) {
  return keyValues(
    Object.entries(quality)
      .filter(([, value]) => value !== null)
      .map(([key, value]) => {
        const [label, unit, digits] = QUALITY[key] || [key, "", 3];
        if (digits === null) return [label, significant(value, unit)];
        return [label, unit ? withUnit(value, unit, digits) : number(value, digits)];
      }),
  );
}
