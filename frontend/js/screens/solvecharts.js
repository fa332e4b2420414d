// The solve page's charts and what they say in words: the stacked plan (elevation, power,
// speed, W' balance, mode, with the wind, the corner caps and where watts matter most) and
// the cost curve of fewer segments. The page asks the API; these only shape what it drew.

import { api } from "../api.js";
import { h } from "../dom.js";
import { duration, kmMark, number } from "../format.js";
import { draw, elevationRange, elevationTraces } from "../plot.js";

// The optimal control's modes (the paper's Eq. 34), as the legend names them.
const MODES = [
  ["max", "At the power limit (CP + alpha·w)", "#b2182b"],
  ["singular", "Constant speed (singular)", "#1d70b8"],
  ["cp", "At CP", "#00703c"],
  ["coast", "Coasting (0 W)", "#b1b4b6"],
  ["recover", "Recovering (below CP)", "#f47738"],
];

// The stacked plan of a done solve (`result`) on its course, with the other `strategies`.
export async function drawPlan(chart, result, course, strategies) {
  const traces = planTraces(result, course, strategies);
  await draw(chart, traces, stackedLayout(course, result.insights || null, result.wind, speedTop(traces)));
}

// What fewer segments cost: the segmented plan's cost curve (the API's `cost_curve`, each plan
// ridden on the solve's problem), the default plan marked on it.
export function planCostCurve(solve) {
  const caption = h("p", { class: "hint cost-curve-caption" }, "Riding the plans of other segment counts…");
  const chart = h("div", { class: "chart chart-cost-curve", role: "img", "aria-label": "Seconds lost against the full solution by the number of segments" });
  const section = h("section", { class: "cost-curve" }, h("h2", null, "What fewer segments cost"), caption, chart);
  api(`/solves/${solve.id}/plan?format=segments-json&plan=default`)
    .then(async (plan) => {
      const curve = plan.cost_curve || [];
      if (!plan.cost || !curve.length) {
        caption.textContent = "The plan was not ridden, so its cost is not known.";
        chart.hidden = true;
        return;
      }
      const used = plan.segments.length;
      const edited = solve.plan && solve.plan.plan === "edited" ? " (the downloads give the coach's edit of it, below)" : "";
      caption.textContent = `The automatic plan${edited}: ${used} segments, ${number(plan.cost.cost_s, 1)} s behind the full solution (${number(plan.cost.cost_percent, 2)} %).`;
      await draw(
        chart,
        [
          { x: curve.map((p) => p.segments), y: curve.map((p) => p.seconds_lost), name: "Seconds lost", mode: "lines+markers", line: { color: "#1d70b8" } },
          { x: [used], y: [plan.cost.cost_s], name: "The automatic plan", mode: "markers", marker: { size: 12, color: "#d4351c" } },
        ],
        { xaxis: { title: { text: "Segments" }, dtick: 5 }, yaxis: { title: { text: "Seconds lost" }, rangemode: "tozero" }, hovermode: "closest" },
      );
    })
    .catch((error) => {
      caption.textContent = `The cost curve could not be drawn: ${error.message}`;
      chart.hidden = true;
    });
  return section;
}

const STRATEGY_STYLE = {
  "constant-power": { color: "#505a5f", dash: "dash" },
  "self-paced": { color: "#f47738", dash: "solid" },
};

function planTraces(result, course, strategies) {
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
    ...elevationPanel(result, course),
    line([...result.power_w, result.power_w[result.power_w.length - 1]], km, "y2", "Optimal power", "#b2182b", "W", 0),
    line(result.speed_mps.map((v) => v * 3.6), km, "y3", "Speed", "#1d70b8", "km/h", 1),
    ...(capsShown(result) ? [capTrace(result.speed_limits, km)] : []),
    line(result.w_j.map((w) => w / 1000), km, "y4", "W' balance", "#4c2c92", "kJ", 2),
    ...strategies.strategies.filter((s) => s.name in STRATEGY_STYLE).flatMap((s) => strategyTraces(s, line)),
    ...modeBars.map((bar) => ({ ...bar, legendgroup: "mode" })),
    ...(result.insights ? [insightsBand(result.insights, km[km.length - 1])] : []),
  ].map((trace) => ({ ...trace, xaxis: "x" }));
}

// Where watts matter most (the solution's `insights`): one bar per kilometre under the
// elevation, darker where 1 W more held over that km saves more time.
const WATT_COLORSCALE = [
  [0, "#fff7bc"],
  [0.5, "#fd8d3c"],
  [1, "#7f2704"],
];

function wattEnds(insights, finishKm) {
  const starts = insights.km_start_m.map((d) => d / 1000);
  return starts.map((start, i) => [start, i + 1 < starts.length ? starts[i + 1] : finishKm]);
}

function insightsBand(insights, finishKm) {
  const ends = wattEnds(insights, finishKm);
  const saved = insights.s_per_w.map((value) => (value === null ? 0 : value));
  return {
    x: ends.map(([a, b]) => (a + b) / 2),
    y: ends.map(() => 1),
    width: ends.map(([a, b]) => b - a),
    customdata: saved,
    yaxis: "y6",
    type: "bar",
    name: "Where watts matter most",
    marker: { color: saved, colorscale: WATT_COLORSCALE, cmin: 0, cmax: Math.max(...saved, 1e-9), line: { width: 0 } },
    hovertemplate: "1 W more over this km saves %{customdata:.2f} s<extra>Where watts matter most</extra>",
    showlegend: false,
  };
}

// What the band means, in words, with its colour scale and the value of W' at the start.
export function insightsKey(insights, finishKm) {
  const saved = insights.s_per_w.filter((value) => value !== null);
  const most = Math.max(...saved);
  const [from, to] = wattEnds(insights, finishKm)[insights.s_per_w.indexOf(most)];
  const start = insights.s_per_kj[0];
  return h(
    "div",
    { class: "insights-key" },
    h(
      "p",
      null,
      h("strong", null, "Where watts matter most. "),
      "The band under the elevation shows how many seconds the athlete would save by holding 1 watt more over each kilometre: the darker, the more a watt is worth there. ",
      `A watt is worth most from ${kmMark(1000 * from)} to ${kmMark(1000 * to)} km: ${number(most, 2)} s.`,
      start === null ? null : ` 1 kJ more W' (anaerobic capacity) at the start would save ${number(start, 1)} s.`,
    ),
    h(
      "p",
      { class: "insights-scale", "aria-hidden": "true" },
      h("span", null, "0 s"),
      h("span", { class: "insights-gradient" }),
      h("span", null, `${number(most, 2)} s saved per watt`),
    ),
  );
}

// The elevation panel: the course's profile and, with a wind, the profile it feels like at the
// plan's speed (the solution's `wind.feels_like_elevation_m`, one value per step edge), dashed,
// both in the legend.
function elevationPanel(result, course) {
  const { wind } = result;
  const [profile, grade] = elevationTraces(course.distance_m, course.elevation_m, { yaxis: "y", showscale: false, legend: Boolean(wind) });
  if (!wind) return [profile, grade];
  return [
    { ...profile, name: "Elevation", legendgroup: "elevation" },
    grade,
    {
      x: wind.distance_m.map((d) => d / 1000),
      y: wind.feels_like_elevation_m,
      yaxis: "y",
      type: "scatter",
      mode: "lines",
      line: { color: "#0b0c0c", width: 1.5, dash: "dash" },
      name: "Feels like, with the wind",
      legendgroup: "elevation",
      hovertemplate: "%{y:.0f} m<extra>Feels like</extra>",
    },
  ];
}

// What the wind does to the course, in words, under the chart's title.
export function windSummary(wind) {
  const { strongest_headwind: strongest, climbing_m: climbing, feels_like_climbing_m: felt, wind_ignored: ignored } = wind.summary;
  if (ignored) {
    return h("p", { class: "hint wind-summary" }, "This course has no positions, so the wind's direction along it is unknown: the feels-like profile is the course's own.");
  }
  const blows = strongest.headwind_mps >= 0 ? "headwind" : "tailwind";
  return h(
    "p",
    { class: "wind-summary" },
    `With the wind, the ${number(climbing, 0)} m of climbing feel like ${number(felt, 0)} m (the dashed line). `,
    `Strongest ${blows}: ${number(Math.abs(strongest.headwind_mps), 1)} m/s from km ${number(strongest.from_m / 1000, 1)} to ${number(strongest.to_m / 1000, 1)}, `,
    `where the ${number(100 * strongest.grade, 1)} % grade feels like ${number(100 * strongest.feels_like_grade, 1)} %.`,
  );
}

// Another strategy (the best constant power, a self-paced ride) on the power, speed and W'
// panels, in its own colour and dash, one legend entry for all three.
function strategyTraces(strategy, line) {
  const km = strategy.distance_m.map((d) => d / 1000);
  const style = STRATEGY_STYLE[strategy.name];
  const panels = [
    strategy.power_w && ["y2", [...strategy.power_w, strategy.power_w[strategy.power_w.length - 1]], "W", 0, "hv"],
    strategy.speed_mps && ["y3", strategy.speed_mps.map((v) => v * 3.6), "km/h", 1, "linear"],
    strategy.w_j && ["y4", strategy.w_j.map((w) => w / 1000), "kJ", 2, "linear"],
  ].filter(Boolean);
  return panels.map(([yaxis, y, unit, digits, shape], i) => ({
    ...line(y, km, yaxis, strategy.label, style.color, unit, digits),
    line: { ...style, width: 1.5, shape },
    legendgroup: strategy.name,
    showlegend: i === 0,
  }));
}

// The corner speed limits (the solution's `speed_limits`), in words: what they cost at the finish.
export function speedLimitsSummary(limits, drawn) {
  const { time_s: withS, time_without_s: withoutS, lateral_accel_mps2: grip } = limits;
  const what = grip === null ? "the spin-out speed" : "the corners";
  if (withoutS === null || withoutS === undefined) return null;
  const cost = withS - withoutS;
  const text = Math.round(cost) >= 1
    ? `${what[0].toUpperCase()}${what.slice(1)} cost ${duration(cost)}: ${duration(withS)} with them, ${duration(withoutS)} without.`
    : `${what[0].toUpperCase()}${what.slice(1)} cost nothing here: the plan stays below every limit and finishes in ${duration(withS)}.`;
  const gripText = grip === null ? "" : ` Corners are taken at up to ${number(grip, 1)} m/s² of grip${drawn ? " (the grey line on the speed panel)" : ""}.`;
  return h("p", { class: "speed-limits-summary" }, text + gripText);
}

// Room above the fastest speed ridden at the top of the speed panel when a cap is drawn.
const SPEED_HEADROOM = 1.25;

// Whether a cap falls inside the speed panel (at most SPEED_HEADROOM × the plan's fastest
// speed): caps far above every speed ridden are not drawn, nor named in the legend.
export function capsShown(result) {
  if (!result.speed_limits) return false;
  const top = SPEED_HEADROOM * Math.max(...result.speed_mps);
  return result.speed_limits.cap_mps.some((v) => v !== null && v <= top);
}

// The least speed cap of each step (null: none), a thin grey step line on the speed panel.
function capTrace(limits, km) {
  const capKmh = limits.cap_mps.map((v) => (v === null ? null : v * 3.6));
  return {
    x: km,
    y: [...capKmh, capKmh[capKmh.length - 1]],
    yaxis: "y3",
    type: "scatter",
    mode: "lines",
    line: { color: "#6f777b", width: 1, shape: "hv" },
    name: "Corner speed limit",
    hovertemplate: "%{y:.1f} km/h<extra>Corner speed limit</extra>",
  };
}

// The top of the speed panel when a speed limit is drawn: room above the fastest speed ridden,
// so that the caps far from any corner (hundreds of km/h) do not flatten the speeds.
function speedTop(traces) {
  if (!traces.some((t) => t.name === "Corner speed limit")) return null;
  const speeds = traces.filter((t) => t.yaxis === "y3" && t.name !== "Corner speed limit").flatMap((t) => t.y);
  return SPEED_HEADROOM * Math.max(...speeds);
}

function stackedLayout(course, insights = null, wind = null, speedTopKmh = null) {
  const elevations = wind ? [...course.elevation_m, ...wind.feels_like_elevation_m] : course.elevation_m;
  const axis = (title, domain) => ({ title: { text: title }, domain, zeroline: false, fixedrange: true });
  const band = insights
    ? {
        height: 820,
        yaxis: { ...axis("Elevation (m)", [0.84, 1]), range: elevationRange(elevations) },
        yaxis2: axis("Power (W)", [0.55, 0.75]),
        // a horizontal label: the band is too thin for an axis title
        yaxis6: { domain: [0.78, 0.82], fixedrange: true, range: [0, 1], tickvals: [0.5], ticktext: ["s per W"], ticks: "", tickfont: { size: 11 } },
      }
    : {};
  return {
    height: 760,
    barmode: "overlay",
    bargap: 0,
    showlegend: true,
    legend: { orientation: "h", y: -0.1 },
    margin: { l: 60, r: 20, t: 10, b: 70 },
    xaxis: { title: { text: "Distance (km)" }, anchor: "y5", showspikes: true, spikemode: "across", spikethickness: 1 },
    yaxis: { ...axis("Elevation (m)", [0.8, 1]), range: elevationRange(elevations) },
    yaxis2: axis("Power (W)", [0.55, 0.78]),
    yaxis3: speedTopKmh ? { ...axis("Speed (km/h)", [0.3, 0.53]), range: [0, speedTopKmh] } : axis("Speed (km/h)", [0.3, 0.53]),
    yaxis4: axis("W' (kJ)", [0.08, 0.28]),
    yaxis5: { domain: [0, 0.05], showticklabels: false, fixedrange: true, range: [0, 1], title: { text: "Mode" } },
    ...band,
  };
}
