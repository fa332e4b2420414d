import { api } from "../api.js";
import { h, keyValues, link, loading, show } from "../dom.js";
import { number, significant, when, withUnit } from "../format.js";
import { PROFILE_KEYS } from "../profile.js";
import { TEST_KINDS } from "./athlete.js";
import { fact } from "./courses.js";
import { quantity, statusTag } from "./parts.js";

const POLL_MS = 500;

// How the page writes each fitted value: AWC in kJ, as coaches say it.
const FITTED = {
  cp_w: ["CP", 1, "W", 0],
  awc_j: ["AWC", 1 / 1000, "kJ", 1],
  alpha_per_s: ["alpha", 1, "1/s", 4],
  recovery_a: ["a", 1, "", 4],
  recovery_b_w: ["b", 1, "W", 1],
};

const QUALITY = {
  r_squared: ["R²", "", 3],
  residual_w: ["RMS residual", "W", 1],
  cp_se_w: ["Standard error of CP", "W", null],
  awc_se_j: ["Standard error of AWC", "J", null],
  alpha_se_per_s: ["Standard error of alpha", "1/s", null],
};

// A lab test: progress while the fit runs, then the fitted values with units, the fit's
// quality and warnings, and applying them to the athlete's profile.
export async function testPage({ user, id }) {
  show("Lab test", h("h1", null, `Test ${id}`), loading("the test"));
  let test = await api(`/tests/${id}`);
  const athlete = await api(`/athletes/${test.athlete_id}`);
  const kind = (TEST_KINDS.find(([value]) => value === test.kind) || [null, test.kind])[1];
  const heading = [
    h("p", { class: "breadcrumbs" }, link("/", "Home"), " › ", link(`/athletes/${athlete.id}`, athlete.name), ` › Test ${id}`),
    h("h1", null, `${kind}: ${test.filename}`),
  ];
  while (test.status === "queued" || test.status === "running") {
    show(
      `Test ${id}`,
      heading,
      h("p", null, statusTag(test.status), " fitting the recording…"),
      h("progress", { class: "progress", "aria-label": "Fitting the test" }),
    );
    await new Promise((resolve) => setTimeout(resolve, POLL_MS));
    test = await api(`/tests/${id}`);
  }
  const canApply = user.role === "coach" && athlete.coach_id === user.id && test.fit;
  const applied = h("p", { class: "applied", role: "status" }, test.applied_at ? `Applied to the profile ${when(test.applied_at)}.` : "");
  const apply = canApply
    ? h(
        "button",
        {
          type: "button",
          class: "button",
          onclick: async (event) => {
            event.target.disabled = true;
            try {
              await api(`/tests/${id}/apply`, { method: "POST" });
              applied.textContent = "Applied to the profile. ";
              applied.append(link(`/athletes/${athlete.id}`, `See ${athlete.name}'s profile`));
            } catch (error) {
              applied.textContent = error.detail;
              applied.classList.add("problem-detail");
            } finally {
              event.target.disabled = false;
            }
          },
        },
        "Apply to profile",
      )
    : null;
  show(
    `Test ${id}`,
    heading,
    keyValues([
      ["Status", statusTag(test.status)],
      ["Uploaded", when(test.created_at)],
      ["Finished", when(test.finished_at)],
    ]),
    test.error ? h("p", { class: "problem-detail" }, test.error) : null,
    test.fit ? h("h2", null, "Fitted values") : null,
    test.fit ? fittedFacts(test.fit) : null,
    test.warnings.length
      ? h("div", { class: "warning-text" }, h("h2", null, "Warnings"), h("ul", null, test.warnings.map((w) => h("li", null, w))))
      : null,
    test.quality ? h("h2", null, "Fit quality") : null,
    test.quality ? qualityTable(test.quality) : null,
    apply,
    applied,
  );
}

function fittedFacts(fit) {
  return h(
    "dl",
    { class: "facts fitted" },
    Object.entries(fit).map(([key, value]) => {
      const [label, scale, unit, digits] = FITTED[key] || [PROFILE_KEYS.find((k) => k.key === key)?.label || key, 1, "", 3];
      return fact(label, quantity(value * scale, unit, digits));
    }),
  );
}

function qualityTable(quality) {
  return keyValues(
    Object.entries(quality)
      .filter(([, value]) => value !== null)
      .map(([key, value]) => {
        const [label, unit, digits] = QUALITY[key] || [key, "", 3];
        if (digits === null) return [label, significant(value, unit)];
        return [label, unit ? withUnit(value, unit, digits) : number(value, digits)];
      }),
  );
}
