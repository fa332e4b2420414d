import { api } from "../api.js";
import { h, show } from "../dom.js";
import { button, field, onSubmit } from "../forms.js";

// An invitation link from a coach (/invitations/<token>): choose a password, which makes the
// athlete's account and signs them in.
export function invitationPage(token, then) {
  const form = h(
    "form",
    { class: "form narrow" },
    field({
      name: "password",
      label: "Choose a password",
      hint: "At least 10 characters; a few unrelated words make a good one.",
      type: "password",
      autocomplete: "new-password",
    }),
    button("Make my account"),
  );
  onSubmit(form, async (data) => {
    await api("/invitations/accept", { method: "POST", json: { token, password: data.get("password") } });
    window.history.replaceState(null, "", "/");
    await then();
  });
  show(
    "Your invitation",
    h("h1", null, "Your invitation"),
    h("p", null, "Your coach invited you to see your profile, tests and pacing plans. Choose a password to make your account; you sign in with the email your coach gave."),
    form,
  );
  form.querySelector("input").focus();
}
