// A button that does one thing on the API (delete, cancel, retry, solve again, apply): it asks
// `question` first where one is given, is disabled while it runs, and shows a refusal's
// detail in `refusal` (refusalArea(), which buttons of one section may share).

import { h } from "./dom.js";

export function refusalArea() {
  return h("p", { class: "problem-detail", role: "alert", hidden: true });
}

// `run(button)` does the work; `once`: the button stays disabled after it succeeds (a page
// that opens next, a job being cancelled), else it can be pressed again.
export function actionButton(label, { run, refusal, question, className = "button", once = false }) {
  const button = h(
    "button",
    {
      type: "button",
      class: className,
      onclick: async () => {
        if (question && !window.confirm(question)) return;
        button.disabled = true;
        refusal.hidden = true;
        let done = false;
        try {
          await run(button);
          done = true;
        } catch (error) {
          if (!("status" in error)) throw error;
          refusal.textContent = error.detail;
          refusal.hidden = false;
        } finally {
          if (!(done && once)) button.disabled = false;
        }
      },
    },
    label,
  );
  return button;
}
