// The new-solve form. Its fields are the API's description of the solve options
// (`GET /solve-options`: each option's label, SI unit, range, default, help and group), so
// an option added to the solve request is shown here with nothing to change in this file.

import { all, api } from "../api.js";
import { h, link, loading, show } from "../dom.js";
import { button, field, numberOrText, onSubmit, select } from "../forms.js";
import { courseLabel } from "./parts.js";

// The one option whose null is not its default: null turns the corner limits off, which the
// form asks with a switch of its own before the grip.
const CORNER_GRIP = "lateral_accel_mps2";

// A value of a range or a default as people write it: 0.5, 86,400, −30.
const plain = (value) => Number(value).toLocaleString("en-GB", { maximumFractionDigits: 6 }).replace("-", "−");

// A number with its unit: "4 m/s²", "360°" (a degree sign goes without a space), "2,000".
const withItsUnit = (text, unit) => (unit === "°" ? `${text}°` : unit ? `${text} ${unit}` : text);

function rangeText({ minimum, maximum, unit }) {
  return withItsUnit(minimum < 0 ? `${plain(minimum)} to ${plain(maximum)}` : `${plain(minimum)}–${plain(maximum)}`, unit);
}

// The hint under a number: its range, the option's help and, where the default is a number,
// what an empty field means.
function hintOf(option) {
  const range = option.minimum !== null && option.maximum !== null ? `${rangeText(option)}.` : null;
  const empty = typeof option.default === "number" ? `Empty: ${withItsUnit(plain(option.default), option.unit)}.` : null;
  return [range, option.help, empty].filter(Boolean).join(" ");
}

function control(option) {
  if (option.choices) {
    const choices = option.choices.map((choice) => [String(choice.value), choice.label]);
    return select({ name: option.key, label: option.label, hint: option.help, options: choices, value: String(option.default) });
  }
  return field({
    name: option.key,
    label: option.unit ? `${option.label} (${option.unit})` : option.label,
    hint: hintOf(option),
    inputmode: option.type === "integer" ? "numeric" : "decimal",
    width: "short",
  });
}

function cornerSwitch() {
  return select({
    name: "corner_limits",
    label: "Corner speed limits",
    hint: "From the course's positions: the rider brakes into each corner. A course without positions has none.",
    options: [["on", "On"], ["off", "Off: ride every corner at full speed"]],
    value: "on",
  });
}

function controls(options) {
  return options.map((option) => (option.key === CORNER_GRIP ? [cornerSwitch(), control(option)] : control(option)));
}

// The options a filled form asks for: each choice as its value, each number given as a
// number (or its text, for the API to say what is wrong with it); empty ones left out.
function optionsOf(data, described) {
  const options = {};
  for (const option of described) {
    const value = data.get(option.key);
    if (option.choices) {
      const choice = option.choices.find((c) => String(c.value) === value);
      if (choice) options[option.key] = choice.value;
      continue;
    }
    const number = numberOrText(value);
    if (number !== undefined) options[option.key] = number;
  }
  if (data.get("corner_limits") === "off") options[CORNER_GRIP] = null;
  return options;
}

export async function newSolvePage() {
  show("New solve", h("h1", null, "New solve"), loading("athletes, courses and the solve options"));
  const [athletes, courses, described] = await Promise.all([all("/athletes"), all("/courses"), api("/solve-options")]);
  const given = new URLSearchParams(window.location.search);
  const grouped = described.groups.map((group) => {
    const fields = controls(described.options.filter((option) => option.group === group.key));
    return group.title ? h("fieldset", { class: "fieldset" }, h("legend", null, group.title), fields) : fields;
  });
  const form = h(
    "form",
    { class: "form narrow" },
    select({ name: "athlete_id", label: "Athlete", options: athletes.map((a) => [String(a.id), a.name]), value: given.get("athlete_id") }),
    select({ name: "course_id", label: "Course", options: courses.map((c) => [String(c.id), courseLabel(c)]), value: given.get("course_id") }),
    field({ name: "race_date", label: "Race date (optional)", hint: "It heads the race card. Empty: the card shows the day it is printed.", type: "date", width: "short" }),
    grouped,
    button("Start the solve"),
  );
  onSubmit(form, async (data) => {
    const solve = await api("/solves", {
      method: "POST",
      json: {
        athlete_id: Number(data.get("athlete_id")),
        course_id: Number(data.get("course_id")),
        options: optionsOf(data, described.options),
        ...(data.get("race_date") ? { race_date: data.get("race_date") } : {}),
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
