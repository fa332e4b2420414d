import { api } from "../api.js";
import { h, show } from "../dom.js";
import { button, field, onSubmit } from "../forms.js";

// Sign in with email and password: the API sets the session and CSRF cookies.
export function signIn(then) {
  const form = h(
    "form",
    { class: "form narrow" },
    field({ name: "email", label: "Email", type: "email", autocomplete: "username" }),
    field({ name: "password", label: "Password", type: "password", autocomplete: "current-password" }),
    button("Sign in"),
  );
  onSubmit(form, async (data) => {
    await api("/auth/login", {
      method: "POST",
      json: { email: data.get("email"), password: data.get("password") },
    });
    await then();
  });
  show(
    "Sign in",
    h("h1", null, "Sign in"),
    h("p", null, "Sign in to plan pacing for your athletes and courses."),
    form,
    h(
      "p",
      { class: "hint" },
      "On a new server, ",
      h("code", null, "make run"),
      " prints the demo coach's email and password once; ",
      h("code", null, "pacinglab seed --reset-password"),
      " makes a new one.",
    ),
  );
  form.querySelector("input").focus();
}
