import { all, api } from "../api.js";
import { h, loading, show } from "../dom.js";
import { button, field, numberOrText, onSubmit } from "../forms.js";
import { isUnderWay, poll } from "../poll.js";
import { athletesTable, courseUploadForm, coursesTable, solvesTable } from "./parts.js";

const RECENT_SOLVES = 10;
const REFRESH_MS = 2000;

// Redraw the recent solves every REFRESH_MS while any is queued or running, until the page
// shows another screen.
async function followSolves(area, solves, athletes, courses) {
  await poll(solves, {
    read: () => api(`/solves?limit=${RECENT_SOLVES}`),
    going: (page) => page.items.some(isUnderWay),
    alive: () => area.isConnected,
    everyMs: REFRESH_MS,
    shown: (page) => {
      // a keyboard user on one of the solves' links keeps the focus there through the redraw
      const focused = area.contains(document.activeElement) ? document.activeElement.getAttribute("href") : null;
      area.replaceChildren(solvesTable(page.items, athletes, courses));
      if (focused) area.querySelector(`a[href="${focused}"]`)?.focus();
    },
  });
}

// The coach's home: athletes (and adding one), courses (and uploading one), recent solves.
export async function home({ user }) {
  const isCoach = user.role === "coach";
  show("Home", h("h1", null, "Home"), loading("your athletes, courses and solves"));
  const [athletes, courses, solves] = await Promise.all([
    all("/athletes"),
    all("/courses"),
    api(`/solves?limit=${RECENT_SOLVES}`),
  ]);
  const redraw = () => home({ user });
  const recent = h("div", { class: "recent-solves", "aria-live": "polite" }, solvesTable(solves.items, athletes, courses));
  show(
    "Home",
    h("h1", null, "Home"),
    h(
      "section",
      { class: "section", "aria-labelledby": "athletes-heading" },
      h("h2", { id: "athletes-heading" }, isCoach ? "Your athletes" : "Your profile"),
      athletesTable(athletes),
      isCoach ? addAthleteForm(redraw) : null,
    ),
    h(
      "section",
      { class: "section", "aria-labelledby": "courses-heading" },
      h("h2", { id: "courses-heading" }, "Courses"),
      coursesTable(courses, { canUpload: isCoach }),
      isCoach ? courseUploadForm(redraw) : null,
    ),
    h(
      "section",
      { class: "section", "aria-labelledby": "solves-heading" },
      h("h2", { id: "solves-heading" }, "Recent solves"),
      recent,
    ),
  );
  followSolves(recent, solves, athletes, courses).catch((error) => {
    if (!("status" in error)) throw error;
    recent.append(h("p", { class: "problem-detail" }, `The solves' status stopped updating: ${error.detail}. Reload the page to see it.`));
  });
}

const OPTIONAL = ["alpha_per_s", "mass_kg"];

function addAthleteForm(added) {
  const form = h(
    "form",
    { class: "form" },
    h("h3", null, "Add an athlete"),
    field({ name: "name", label: "Name", autocomplete: "off" }),
    h(
      "div",
      { class: "form-row" },
      field({ name: "cp_w", label: "CP (W)", hint: "Critical power", inputmode: "decimal", width: "short" }),
      field({ name: "awc_j", label: "AWC (J)", hint: "Anaerobic work capacity", inputmode: "decimal", width: "short" }),
      field({ name: "alpha_per_s", label: "Alpha (1/s)", hint: "Optional", inputmode: "decimal", width: "short" }),
      field({ name: "mass_kg", label: "Mass (kg)", hint: "Optional; 70 kg if empty", inputmode: "decimal", width: "short" }),
    ),
    button("Add athlete"),
  );
  onSubmit(form, async (data) => {
    const profile = { cp_w: numberOrText(data.get("cp_w")), awc_j: numberOrText(data.get("awc_j")) };
    for (const key of OPTIONAL) {
      const value = numberOrText(data.get(key));
      if (value !== undefined) profile[key] = value;
    }
    const athlete = await api("/athletes", { method: "POST", json: { name: data.get("name"), profile } });
    window.location.assign(`/athletes/${athlete.id}`);
  });
  return form;
}
