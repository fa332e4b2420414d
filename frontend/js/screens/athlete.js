import { all, api } from "../api.js";
import { h, link, loading, show, table } from "../dom.js";
import { button, field, fileField, numberOrText, onSubmit, select } from "../forms.js";
import { when } from "../format.js";
import { PROFILE_KEYS, SOURCE_TEXT } from "../profile.js";
import { empty, quantity, statusTag } from "./parts.js";
import { intervalRefusal, protocolsSection } from "./protocols.js";

export const TEST_KINDS = [
  ["3mt", "3MT (3-minute all-out test)"],
  ["interval", "Interval test"],
  ["ride", "Ride"],
];

// An athlete: the profile with units and where each value came from, editing it (their
// coach), their lab tests and uploading more, the tests as trainer workouts, and (their
// coach) an invitation to an account of their own.
export async function athletePage({ user, id }) {
  show("Athlete", h("h1", null, "Athlete"), loading("the athlete"));
  const athlete = await api(`/athletes/${id}`);
  const [history, tests, refusal] = await Promise.all([
    all(`/athletes/${id}/history`),
    all(`/tests?athlete_id=${id}`),
    intervalRefusal(id),
  ]);
  const canEdit = user.role === "coach" && athlete.coach_id === user.id;
  const redraw = () => athletePage({ user, id });
  show(
    athlete.name,
    h("p", { class: "breadcrumbs" }, link("/", "Home"), " › ", athlete.name),
    h("h1", null, athlete.name),
    h(
      "section",
      { class: "section", "aria-labelledby": "profile-heading" },
      h("h2", { id: "profile-heading" }, "Profile"),
      profileTable(athlete.profile, history),
      canEdit ? editForm(athlete, redraw) : null,
    ),
    h(
      "section",
      { class: "section", "aria-labelledby": "tests-heading" },
      h("h2", { id: "tests-heading" }, "Lab tests"),
      testsTable(tests),
      canEdit ? testUploadForm(athlete, redraw) : null,
    ),
    protocolsSection(athlete, refusal, canEdit),
    canEdit ? accountSection(athlete) : null,
  );
}

function profileTable(profile, history) {
  const latest = new Map();
  for (const change of history) if (!latest.has(change.key)) latest.set(change.key, change);
  return table(
    null,
    ["", "Value", "Where it came from"],
    PROFILE_KEYS.map(({ key, label, unit, digits }) => {
      const change = latest.get(key);
      const unset = profile[key] === null || profile[key] === undefined;
      // A default was never given: no one and no date to name.
      const given = change && change.source !== "default";
      return [
        label,
        quantity(profile[key], unit, digits),
        unset ? "not set" : given ? origin(change) : SOURCE_TEXT.default,
      ];
    }),
  );
}

function origin(change) {
  const source = SOURCE_TEXT[change.source] || change.source;
  const test = change.lab_test_id
    ? [" ", link(`/tests/${change.lab_test_id}`, `test ${change.lab_test_id}`)]
    : [];
  return h("span", null, source, test, `, ${when(change.created_at)}`);
}

function editForm(athlete, changed) {
  const form = h(
    "form",
    { class: "form" },
    h("p", { class: "hint" }, "Empty an optional value to go back to its default."),
    h(
      "div",
      { class: "form-row" },
      PROFILE_KEYS.map(({ key, label, unit, hint }) =>
        field({
          name: key,
          label: unit ? `${label} (${unit})` : label,
          hint,
          value: athlete.profile[key],
          inputmode: "decimal",
          width: "short",
        }),
      ),
    ),
    button("Save profile"),
  );
  onSubmit(form, async (data) => {
    const changes = {};
    for (const { key } of PROFILE_KEYS) {
      const value = numberOrText(data.get(key));
      const before = athlete.profile[key] ?? undefined;
      if (value === before) continue;
      changes[key] = value === undefined ? null : value;
    }
    if (Object.keys(changes).length === 0) return;
    await api(`/athletes/${athlete.id}`, { method: "PATCH", json: changes });
    await changed();
  });
  return h("details", { class: "details" }, h("summary", null, "Edit the profile"), form);
}

function testsTable(tests) {
  if (tests.length === 0) {
    return empty("No lab tests yet: upload a 3MT recording below to fit CP, AWC and alpha.");
  }
  return table(
    null,
    ["Test", "Kind", "File", "Status", "Uploaded"],
    tests.map((test) => [
      link(`/tests/${test.id}`, `Test ${test.id}`),
      (TEST_KINDS.find(([kind]) => kind === test.kind) || [null, test.kind])[1],
      test.filename,
      statusTag(test.status),
      when(test.created_at),
    ]),
  );
}

function testUploadForm(athlete, uploaded) {
  const form = h(
    "form",
    { class: "form" },
    h("h3", null, "Upload tests"),
    dropZone(
      fileField({
        name: "file",
        label: "Recordings",
        hint: "FIT, TCX, GPX or CSV with power; choose several at once, or drop them here",
        multiple: true,
      }),
    ),
    select({ name: "kind", label: "Test kind", options: TEST_KINDS, value: "3mt" }),
    button("Upload"),
  );
  onSubmit(form, async (data) => {
    const files = data.getAll("file").filter((file) => file && file.name);
    // With no file chosen the API's answer says so, next to the file input.
    const made = [];
    for (const file of files.length ? files : [null]) {
      const body = new FormData();
      if (file) body.append("file", file);
      body.append("kind", data.get("kind"));
      made.push(await api(`/athletes/${athlete.id}/tests`, { method: "POST", form: body }));
    }
    // One test: follow its fit; several: the list shows each one's status.
    if (made.length === 1) window.location.assign(`/tests/${made[0].id}`);
    else await uploaded();
  });
  return form;
}

// Files dropped on the group go into its file input, as if chosen there.
function dropZone(group) {
  const input = group.querySelector("input[type=file]");
  group.classList.add("drop-zone");
  group.addEventListener("dragover", (event) => {
    event.preventDefault();
    group.classList.add("drop-zone-active");
  });
  group.addEventListener("dragleave", () => group.classList.remove("drop-zone-active"));
  group.addEventListener("drop", (event) => {
    event.preventDefault();
    group.classList.remove("drop-zone-active");
    input.files = event.dataTransfer.files;
  });
  return group;
}

// The athlete's own account: linked already, or a one-time invitation link to hand them
// (POST /athletes/{id}/invitations; no mail is sent).
function accountSection(athlete) {
  const heading = h("h2", { id: "account-heading" }, "The athlete's account");
  if (athlete.user_id !== null) {
    return h(
      "section",
      { class: "section", "aria-labelledby": "account-heading" },
      heading,
      h("p", { class: "notice", "data-account": "linked" }, `${athlete.name} has an account of their own: they sign in and see this profile, their tests and their solves.`),
    );
  }
  const made = h("div", { class: "invitation-made", role: "status" });
  const form = h(
    "form",
    { class: "form narrow" },
    field({
      name: "email",
      label: "Email",
      hint: "The address the athlete will sign in with. A new invitation replaces one not used yet.",
      type: "email",
      autocomplete: "off",
    }),
    button("Invite the athlete"),
  );
  onSubmit(form, async (data) => {
    made.replaceChildren();
    const invitation = await api(`/athletes/${athlete.id}/invitations`, {
      method: "POST",
      json: { email: data.get("email") },
    });
    form.reset();
    made.replaceChildren(invitationLink(invitation));
  });
  return h(
    "section",
    { class: "section", "aria-labelledby": "account-heading" },
    heading,
    h("p", { "data-account": "none" }, `${athlete.name} has no account yet. Invite them: they open the link, choose a password, and then see this profile, their tests and their solves.`),
    form,
    made,
  );
}

// The link, shown this once, with its expiry and a button that copies it.
function invitationLink(invitation) {
  const input = h("input", {
    id: "invitation-url",
    class: "input invitation-url",
    type: "text",
    readonly: true,
    value: invitation.url,
  });
  const copied = h("span", { class: "hint", role: "status" });
  const copy = h(
    "button",
    {
      type: "button",
      class: "button",
      onclick: async () => {
        input.select();
        try {
          await navigator.clipboard.writeText(invitation.url);
        } catch {
          document.execCommand("copy"); // a page served over plain http has no clipboard API
        }
        copied.textContent = "Copied.";
      },
    },
    "Copy the link",
  );
  return h(
    "div",
    { class: "notice" },
    h("h3", null, `Invitation for ${invitation.email}`),
    h(
      "p",
      null,
      "Hand this link to the athlete yourself (a message, a note): no mail is sent, and it is shown only this once. ",
      `It works once, until ${when(invitation.expires_at)}.`,
    ),
    h("label", { class: "label", for: "invitation-url" }, "Invitation link"),
    input,
    h("p", { class: "copy-row" }, copy, " ", copied),
  );
}
