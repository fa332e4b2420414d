// Charts: Plotly.js is loaded when a screen first draws (its path, which carries its version,
// is in the page's <meta name="pacinglab-plotly">); a figure is drawn and redrawn with
// Plotly.react and follows its container's width through a ResizeObserver.

let plotlyLoaded = null;

function plotly() {
  if (!plotlyLoaded) {
    plotlyLoaded = new Promise((resolve, reject) => {
      const script = document.createElement("script");
      script.src = document.querySelector('meta[name="pacinglab-plotly"]').content;
      script.addEventListener("load", () => resolve(window.Plotly));
      script.addEventListener("error", () => reject(new Error("Plotly.js could not be loaded")));
      document.head.append(script);
    });
  }
  return plotlyLoaded;
}

const CONFIG = { displaylogo: false, responsive: false, modeBarButtonsToRemove: ["select2d", "lasso2d"] };

const BASE_LAYOUT = {
  font: { family: "system-ui, -apple-system, Segoe UI, Roboto, Arial, sans-serif", size: 13 },
  margin: { l: 60, r: 20, t: 10, b: 45 },
  paper_bgcolor: "#fff",
  plot_bgcolor: "#fff",
  hovermode: "x unified",
  legend: { orientation: "h", y: -0.12 },
};

const observed = new WeakSet();

export async function draw(element, data, layout) {
  const Plotly = await plotly();
  await Plotly.react(element, data, { ...BASE_LAYOUT, ...layout }, CONFIG);
  if (!observed.has(element)) {
    observed.add(element);
    new ResizeObserver(() => {
      if (element.isConnected) Plotly.Plots.resize(element);
    }).observe(element);
  }
}

// Grade colours, from descent (blue) through flat (grey) to climbing (red), in %.
export const GRADE_COLORSCALE = [
  [0, "#2166ac"],
  [0.35, "#92c5de"],
  [0.5, "#bababa"],
  [0.65, "#f4a582"],
  [1, "#b2182b"],
];
export const GRADE_LIMIT_PERCENT = 10;

// The grade of each step of a profile, in %, for colouring only (the numbers are the API's).
export function gradesPercent(distanceM, elevationM) {
  return distanceM.map((d, i) => {
    const j = Math.min(i + 1, distanceM.length - 1);
    const k = j === i ? i - 1 : i;
    const run = distanceM[j] - distanceM[k];
    return run > 0 ? (100 * (elevationM[j] - elevationM[k])) / run : 0;
  });
}

// An elevation axis over the course's own range, with a margin (not down to sea level).
export function elevationRange(elevationM) {
  const low = Math.min(...elevationM);
  const high = Math.max(...elevationM);
  const margin = Math.max(5, 0.1 * (high - low));
  return [low - margin, high + margin];
}

// The grade scale, under the chart: as wide as a phone allows.
const GRADE_COLORBAR = {
  title: { text: "Grade (%)", side: "top" },
  orientation: "h",
  thickness: 10,
  len: 0.9,
  x: 0.5,
  xanchor: "center",
  y: -0.36,
  yanchor: "top",
  tickangle: 0,
  dtick: 5,
};

export function elevationTraces(
  distanceM,
  elevationM,
  { xaxis = "x", yaxis = "y", showscale = true, legend = false } = {},
) {
  const km = distanceM.map((d) => d / 1000);
  return [
    {
      x: km,
      y: elevationM,
      xaxis,
      yaxis,
      type: "scatter",
      mode: "lines",
      fill: "tozeroy",
      fillcolor: "rgba(177,180,182,0.25)",
      line: { color: "rgba(80,90,95,0.6)", width: 1 },
      name: legend ? "Cleaned" : "Elevation",
      hovertemplate: "%{y:.0f} m<extra>Elevation</extra>",
      showlegend: legend,
    },
    {
      x: km,
      y: elevationM,
      xaxis,
      yaxis,
      type: "scatter",
      mode: "markers",
      marker: {
        size: 4,
        color: gradesPercent(distanceM, elevationM),
        colorscale: GRADE_COLORSCALE,
        cmin: -GRADE_LIMIT_PERCENT,
        cmax: GRADE_LIMIT_PERCENT,
        showscale,
        colorbar: showscale ? GRADE_COLORBAR : undefined,
      },
      name: "Grade",
      hovertemplate: "%{marker.color:.1f} %<extra>Grade</extra>",
      showlegend: false,
    },
  ];
}

// The file's own profile before cleaning, drawn over the cleaned one.
export function rawElevationTrace(distanceM, elevationM) {
  return {
    x: distanceM.map((d) => d / 1000),
    y: elevationM,
    type: "scatter",
    mode: "lines",
    line: { color: "#0b0c0c", width: 1, dash: "dot" },
    name: "File, before cleaning",
    hovertemplate: "%{y:.0f} m<extra>File</extra>",
  };
}
