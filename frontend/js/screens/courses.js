import { actionButton, refusalArea } from "../actions.js";
import { all, api } from "../api.js";
import { h, keyValues, link, loading, show } from "../dom.js";
import { button, field, numberOrText, onSubmit } from "../forms.js";
import { number, when } from "../format.js";
import { draw, elevationRange, elevationTraces, rawElevationTrace } from "../plot.js";
import { courseUploadForm, coursesTable, quantity } from "./parts.js";

export async function coursesPage({ user }) {
  show("Courses", h("h1", null, "Courses"), loading("the courses"));
  const courses = await all("/courses");
  const isCoach = user.role === "coach";
  show(
    "Courses",
    h("h1", null, "Courses"),
    coursesTable(courses, { canUpload: isCoach }),
    isCoach ? courseUploadForm((course) => window.location.assign(`/courses/${course.id}`)) : null,
  );
}

// A course: its elevation profile coloured by grade (and the file's own, before cleaning),
// length, climbing and steepest grades.
export async function coursePage({ user, id }) {
  show("Course", h("h1", null, "Course"), loading("the course"));
  const course = await api(`/courses/${id}`);
  const chart = h("div", { class: "chart chart-elevation", role: "img", "aria-label": `Elevation profile of ${course.name}` });
  show(
    course.name,
    h("p", { class: "breadcrumbs" }, link("/courses", "Courses"), " › ", course.name),
    h("h1", null, course.name),
    h(
      "dl",
      { class: "facts" },
      fact("Length", quantity(course.length_m / 1000, "km", 2)),
      fact("Climbing", quantity(course.climbing_m, "m")),
      fact("Steepest climb", quantity(100 * course.max_grade, "%", 1)),
      fact("Steepest descent", quantity(-100 * course.min_grade, "%", 1)),
    ),
    h("h2", null, "Elevation"),
    chart,
    keyValues([
      ["Points", number(course.points)],
      ["Climbing before cleaning", quantity(course.raw_climbing_m, "m")],
      ["Smoothing", course.smoothing_m > 0 ? quantity(course.smoothing_m, "m") : "none: the file's profile as given"],
      ["Made from", course.version_of_id ? link(`/courses/${course.version_of_id}`, `course ${course.version_of_id}`) : "the uploaded file"],
      ["Repairs", course.repairs.length ? course.repairs.map(String).join("; ") : "none needed"],
      ["File", course.filename],
      ["Added", when(course.created_at)],
    ]),
    user.id === course.owner_id ? manage(course) : null,
  );
  const traces = elevationTraces(course.distance_m, course.elevation_m, { legend: true });
  const raw = course.raw_distance_m ? [rawElevationTrace(course.raw_distance_m, course.raw_elevation_m)] : [];
  const everyElevation = course.elevation_m.concat(course.raw_elevation_m || []);
  await draw(chart, [...traces, ...raw], {
    height: 400,
    margin: { l: 60, r: 20, t: 30, b: 125 },
    legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom" },
    xaxis: { title: { text: "Distance (km)" }, zeroline: false },
    yaxis: { title: { text: "Elevation (m)" }, zeroline: false, range: elevationRange(everyElevation) },
  });
}

// Rename or delete a course of yours; a delete refused while solves use the course says so.
function manage(course) {
  const renameForm = h(
    "form",
    { class: "form narrow" },
    field({ name: "name", label: "Name", value: course.name }),
    button("Rename"),
  );
  onSubmit(renameForm, async (data) => {
    const renamed = await api(`/courses/${course.id}`, { method: "PATCH", json: { name: String(data.get("name")).trim() } });
    document.querySelector("main h1").textContent = renamed.name;
    document.querySelector(".breadcrumbs").lastChild.textContent = renamed.name;
    document.title = `${renamed.name} · PacingLab`;
  });
  const refused = refusalArea();
  const remove = actionButton("Delete this course", {
    className: "button button-warning",
    question: `Delete ${course.name}? Its file and profile go with it.`,
    refusal: refused,
    once: true,
    run: async () => {
      await api(`/courses/${course.id}`, { method: "DELETE" });
      window.location.assign("/courses");
    },
  });
  return h(
    "div",
    { class: "manage" },
    h("h2", null, "Smoothing"),
    versionForm(course),
    h("h2", null, "Rename or delete"),
    renameForm,
    remove,
    refused,
  );
}

// Clean the course's file again with another smoothing, into a new version of the course
// (this one, and the solves on it, stay as they are).
function versionForm(course) {
  const form = h(
    "form",
    { class: "form narrow" },
    field({
      name: "smoothing_m",
      label: "Elevation smoothing (m)",
      hint: `0 takes the file's profile as given; uploads use 50. This course: ${number(course.smoothing_m)} m. Solves on this course keep its profile.`,
      value: course.smoothing_m,
      inputmode: "decimal",
      width: "short",
    }),
    button("Make a new version"),
  );
  onSubmit(form, async (data) => {
    const version = await api(`/courses/${course.id}/versions`, {
      method: "POST",
      json: { smoothing_m: numberOrText(data.get("smoothing_m")) },
    });
    window.location.assign(`/courses/${version.id}`);
  });
  return form;
}

export function fact(term, value) {
  return h("div", { class: "fact" }, h("dt", null, term), h("dd", null, value));
}
