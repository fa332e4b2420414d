// Forms in the GOV.UK pattern: every control has a visible label; a refused answer shows
// each problem next to its field and all of them in a summary at the top of the page.

import { h, main } from "./dom.js";

let counter = 0;

// A labelled text input: {name, label, hint, value, type, inputmode, autocomplete}.
export function field({ name, label, hint, value, type = "text", inputmode, autocomplete, width }) {
  const id = `field-${name}-${++counter}`;
  const input = h("input", {
    id,
    name,
    type,
    inputmode,
    autocomplete,
    class: width ? `input input-${width}` : "input",
    value: value === null || value === undefined ? "" : value,
  });
  return group(id, name, label, hint, input);
}

// A labelled select: options are [value, text] pairs.
export function select({ name, label, hint, options, value }) {
  const id = `field-${name}-${++counter}`;
  const control = h(
    "select",
    { id, name, class: "select" },
    options.map(([optionValue, text]) =>
      h("option", { value: optionValue, selected: optionValue === value }, text),
    ),
  );
  return group(id, name, label, hint, control);
}

// A labelled file input.
export function fileField({ name, label, hint, multiple = false, accept }) {
  const id = `field-${name}-${++counter}`;
  const input = h("input", { id, name, type: "file", class: "file", multiple, accept });
  return group(id, name, label, hint, input);
}

function group(id, name, label, hint, control) {
  const hintId = hint ? `${id}-hint` : null;
  const errorId = `${id}-error`;
  control.setAttribute("aria-describedby", [hintId, errorId].filter(Boolean).join(" "));
  return h(
    "div",
    { class: "form-group", "data-field": name },
    h("label", { class: "label", for: id }, label),
    hint ? h("p", { class: "hint", id: hintId }, hint) : null,
    h("p", { class: "error-message", id: errorId, hidden: true }),
    control,
  );
}

export function button(text, attrs = {}) {
  return h("button", { type: "submit", class: "button", ...attrs }, text);
}

// Clear what an earlier answer said about this form.
export function clearErrors(form) {
  form.querySelectorAll(".form-group-error").forEach((group) => {
    group.classList.remove("form-group-error");
    const message = group.querySelector(".error-message");
    message.hidden = true;
    message.textContent = "";
    group.querySelector("input, select")?.removeAttribute("aria-invalid");
  });
  main().querySelector(".error-summary")?.remove();
}

// Where a problem document points (backend/pacinglab/api/problems.py): each of `errors` names
// its field by `loc`, the path to it in the request (["body", "profile", "cp_w"],
// ["body", "options", "w0_j"]), whose innermost part that is a field of the form is the field
// it is shown next to; a problem without `errors`, or one whose `loc` names no field of the
// form, is shown in the summary only.
export function problemsOf(error, form) {
  const names = new Set([...form.querySelectorAll("[data-field]")].map((g) => g.dataset.field));
  const problems = (error.errors || []).map((issue) => {
    const named = [...(issue.loc || [])].reverse().find((part) => names.has(String(part)));
    return { field: named === undefined ? null : String(named), message: issue.msg };
  });
  return problems.length ? problems : [{ field: null, message: error.detail }];
}

// Show a refused answer: next to each field it names, and in a summary at the top.
export function showProblem(form, error) {
  clearErrors(form);
  const problems = problemsOf(error, form);
  const items = problems.map(({ field: name, message }) => {
    const group = name ? form.querySelector(`[data-field="${name}"]`) : null;
    if (!group) return h("li", null, message);
    group.classList.add("form-group-error");
    const text = group.querySelector(".error-message");
    text.hidden = false;
    text.textContent = message;
    const control = group.querySelector("input, select");
    control.setAttribute("aria-invalid", "true");
    return h(
      "li",
      null,
      h(
        "a",
        {
          href: `#${control.id}`,
          onclick: (event) => {
            event.preventDefault();
            control.focus();
          },
        },
        message,
      ),
    );
  });
  const summary = h(
    "div",
    { class: "error-summary", role: "alert", tabindex: "-1" },
    h("h2", { class: "error-summary-title" }, "There is a problem"),
    h("ul", { class: "error-summary-list" }, items),
  );
  main().prepend(summary);
  summary.focus();
}

// Run `action` on submit, with the button disabled while it runs and its problem shown.
export function onSubmit(form, action) {
  form.setAttribute("novalidate", "");
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    const submit = form.querySelector("button[type=submit]");
    submit.disabled = true;
    try {
      clearErrors(form);
      await action(new FormData(form));
    } catch (error) {
      if (!("status" in error)) throw error;
      showProblem(form, error);
    } finally {
      submit.disabled = false;
    }
  });
}

// A form value as the API reads it: a number where it is one, the text where it is not
// (so that the API says what is wrong with it), absent where empty.
export function numberOrText(value) {
  const text = String(value ?? "").trim();
  if (text === "") return undefined;
  const parsed = Number(text);
  return Number.isFinite(parsed) ? parsed : text;
}
