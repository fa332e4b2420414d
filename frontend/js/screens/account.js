import { h, keyValues, show } from "../dom.js";
import { when } from "../format.js";

export async function accountPage({ user }) {
  show(
    "Account",
    h("h1", null, "Account"),
    keyValues([
      ["Email", user.email],
      ["Role", user.role],
      ["Since", when(user.created_at)],
    ]),
    h("p", null, "Sign out with the button at the top of the page."),
  );
}
