import { api } from "../api.js";
import { h, keyValues, show } from "../dom.js";
import { button, field, onSubmit } from "../forms.js";
import { when } from "../format.js";

// The signed-in user: who they are, a new password, and signing out everywhere.
export async function accountPage({ user }) {
  const changed = h("p", { class: "notice", role: "status", hidden: true });
  const passwordForm = h(
    "form",
    { class: "form narrow" },
    field({ name: "current_password", label: "Current password", type: "password", autocomplete: "current-password" }),
    field({ name: "new_password", label: "New password", hint: "At least 10 characters.", type: "password", autocomplete: "new-password" }),
    button("Change the password"),
  );
  onSubmit(passwordForm, async (data) => {
    changed.hidden = true;
    await api("/users/me/password", {
      method: "POST",
      json: { current_password: data.get("current_password"), new_password: data.get("new_password") },
    });
    passwordForm.reset();
    changed.textContent = "Your password is changed. Your other browsers are signed out; this one stays signed in.";
    changed.hidden = false;
  });
  const everywhereForm = h("form", { class: "form narrow" }, button("Sign out everywhere", { class: "button button-warning" }));
  onSubmit(everywhereForm, async () => {
    await api("/users/me/sign-out-everywhere", { method: "POST" });
    window.location.assign("/");
  });
  show(
    "Account",
    h("h1", null, "Account"),
    keyValues([
      ["Email", user.email],
      ["Role", user.role],
      ["Since", when(user.created_at)],
    ]),
    h("h2", null, "Change the password"),
    changed,
    passwordForm,
    h("h2", null, "Sign out everywhere"),
    h("p", null, "Ends your sessions in every browser, this one included, and revokes all your API tokens. Your password stays the same."),
    everywhereForm,
  );
}
