import { h, show } from "../dom.js";

export function notFound(detail) {
  show(
    "Page not found",
    h("h1", null, "Page not found"),
    h("p", null, detail),
    h("p", null, "Check the address, or go back to ", h("a", { href: "/" }, "your home page"), "."),
  );
}

export function problemPage(error) {
  show(
    "There is a problem",
    h("h1", null, "There is a problem"),
    h("p", { class: "problem-detail" }, error.detail),
    h("p", null, h("a", { href: "/" }, "Go to your home page")),
  );
}
