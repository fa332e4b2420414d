// Pieces that more than one screen shows: lists of athletes, courses and solves, and the
// course upload form.

import { api } from "../api.js";
import { h, link, table } from "../dom.js";
import { button, field, fileField, onSubmit } from "../forms.js";
import { STATUS_TEXT, duration, number, when, withUnit } from "../format.js";

export function empty(text) {
  return h("p", { class: "empty" }, text);
}

// A number with its unit that never breaks between the two.
export function quantity(value, unit, digits = 0) {
  return h("span", { class: "number" }, withUnit(value, unit, digits));
}

export function statusTag(status) {
  return h("span", { class: `tag tag-${status}` }, STATUS_TEXT[status] || status);
}

export function athletesTable(athletes) {
  if (athletes.length === 0) return empty("No athletes yet: add one with the form below.");
  return table(
    null,
    ["Name", "CP", "AWC", "Mass"],
    athletes.map((athlete) => [
      link(`/athletes/${athlete.id}`, athlete.name),
      quantity(athlete.profile.cp_w, "W"),
      quantity(athlete.profile.awc_j / 1000, "kJ", 1),
      quantity(athlete.profile.mass_kg, "kg", 1),
    ]),
  );
}

// What tells a course from its other versions: its smoothing, where it is not the usual.
export function smoothingNote(course) {
  const usual = course.smoothing_m === 50 && !course.version_of_id;
  return usual ? "" : course.smoothing_m > 0 ? `smoothed over ${number(course.smoothing_m)} m` : "not smoothed";
}

// A course's name, with its smoothing where that tells it from another version.
export function courseLabel(course) {
  const note = smoothingNote(course);
  return note ? `${course.name} (${note})` : course.name;
}

export function coursesTable(courses, { canUpload }) {
  if (courses.length === 0) {
    return empty(
      canUpload
        ? "No courses yet: upload a GPX, TCX, FIT, GeoJSON or CSV file below."
        : "Your coach has not uploaded a course yet.",
    );
  }
  return table(
    null,
    ["Course", "Length", "Climbing", "Added"],
    courses.map((course) => [
      smoothingNote(course)
        ? h("span", null, link(`/courses/${course.id}`, course.name), h("br"), h("small", { class: "hint" }, smoothingNote(course)))
        : link(`/courses/${course.id}`, course.name),
      quantity(course.length_m / 1000, "km", 1),
      quantity(course.climbing_m, "m"),
      when(course.created_at),
    ]),
  );
}

export function solvesTable(solves, athletes, courses) {
  if (solves.length === 0) return empty("No solves yet: start one from New solve.");
  const athleteName = new Map(athletes.map((a) => [a.id, a.name]));
  const courseName = new Map(courses.map((c) => [c.id, courseLabel(c)]));
  return table(
    null,
    ["Solve", "Athlete and course", "Status"],
    solves.map((solve) => [
      h("span", null, link(`/solves/${solve.id}`, `Solve ${solve.id}`), h("br"), h("small", { class: "hint" }, when(solve.created_at))),
      h(
        "span",
        null,
        athleteName.get(solve.athlete_id) || `athlete ${solve.athlete_id}`,
        h("br"),
        h("small", { class: "hint" }, `on ${courseName.get(solve.course_id) || `course ${solve.course_id}`}`),
      ),
      h(
        "span",
        null,
        statusTag(solve.status),
        solve.status === "running" ? ` ${number(solve.progress * 100)} %` : null,
        solve.status === "done" ? [h("br"), h("span", { class: "number" }, `finish ${duration(solve.total_time_s)}`)] : null,
      ),
    ]),
  );
}

// Upload a course file; `uploaded(course)` is called with the new course.
export function courseUploadForm(uploaded) {
  const form = h(
    "form",
    { class: "form" },
    h("h3", null, "Upload a course"),
    fileField({
      name: "file",
      label: "Course file",
      hint: "GPX, TCX, FIT, GeoJSON, or CSV with distance_m,elevation_m",
    }),
    field({ name: "name", label: "Name (optional)", hint: "Taken from the file when empty" }),
    field({
      name: "smoothing_m",
      label: "Elevation smoothing (m)",
      hint: "0 takes the file's profile as given",
      value: 50,
      inputmode: "decimal",
      width: "short",
    }),
    button("Upload course"),
  );
  onSubmit(form, async (data) => {
    const body = new FormData();
    const file = data.get("file");
    if (file && file.name) body.append("file", file);
    if (String(data.get("name") || "").trim()) body.append("name", data.get("name"));
    const smoothing = String(data.get("smoothing_m") || "").trim();
    if (smoothing) body.append("smoothing_m", smoothing);
    uploaded(await api("/courses", { method: "POST", form: body }));
  });
  return form;
}
