import { all, api } from "../api.js";
import { h, keyValues, link, loading, show } from "../dom.js";
import { number, when } from "../format.js";
import { draw, elevationRange, elevationTraces } from "../plot.js";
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

// A course: its elevation profile coloured by grade, length, climbing and steepest grades.
export async function coursePage({ id }) {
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
      ["Repairs", course.repairs.length ? course.repairs.map(String).join("; ") : "none needed"],
      ["File", course.filename],
      ["Added", when(course.created_at)],
    ]),
  );
  await draw(chart, elevationTraces(course.distance_m, course.elevation_m), {
    height: 380,
    margin: { l: 60, r: 20, t: 10, b: 110 },
    xaxis: { title: { text: "Distance (km)" }, zeroline: false },
    yaxis: { title: { text: "Elevation (m)" }, zeroline: false, range: elevationRange(course.elevation_m) },
  });
}

export function fact(term, value) {
  return h("div", { class: "fact" }, h("dt", null, term), h("dd", null, value));
}
