import { all, api } from "../api.js";
import { h, link, loading, show, table } from "../dom.js";
import { button, onSubmit, select } from "../forms.js";
import { duration, number, when } from "../format.js";
import { statusTag } from "./parts.js";

export async function solvePage({ id }) {
  show("Solve", h("h1", null, `Solve ${id}`), loading("the solve"));
  const solve = await api(`/solves/${id}`);
  const [athlete, course] = await Promise.all([
    api(`/athletes/${solve.athlete_id}`),
    api(`/courses/${solve.course_id}`),
  ]);
  const result = solve.result;
  show(
    `Solve ${id}`,
    h("p", { class: "breadcrumbs" }, link("/", "Home"), ` › Solve ${id}`),
    h("h1", null, `${athlete.name} on ${course.name}`),
    table(null, ["", ""], [
      ["Status", statusTag(solve.status)],
      ["Progress", `${number(solve.progress * 100)} %`],
      ["Asked", when(solve.created_at)],
      ["Finish time", result ? duration(result.total_time_s) : "–"],
    ]),
    solve.error ? h("p", { class: "problem-detail" }, solve.error) : null,
  );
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
  show("New solve", h("h1", null, "New solve"), form);
}
