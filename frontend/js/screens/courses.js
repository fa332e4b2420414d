import { all, api } from "../api.js";
import { h, link, loading, show, table } from "../dom.js";
import { when, withUnit } from "../format.js";
import { courseUploadForm, coursesTable } from "./parts.js";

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

export async function coursePage({ id }) {
  show("Course", h("h1", null, "Course"), loading("the course"));
  const course = await api(`/courses/${id}`);
  show(
    course.name,
    h("p", { class: "breadcrumbs" }, link("/courses", "Courses"), " › ", course.name),
    h("h1", null, course.name),
    table(null, ["", ""], [
      ["Length", withUnit(course.length_m / 1000, "km", 2)],
      ["Climbing", withUnit(course.climbing_m, "m")],
      ["File", course.filename],
      ["Added", when(course.created_at)],
    ]),
  );
}
