import { actionButton, refusalArea } from "../actions.js";
import { api } from "../api.js";
import { h, link, loading, table } from "../dom.js";
import { duration, number } from "../format.js";

// Solve again (the coach): the recorded request with today's solver and the athlete's
// current profile, as a new solve whose page then opens.
export function rerunControl(solve) {
  const refused = refusalArea();
  const again = actionButton("Solve again", {
    className: "button button-secondary",
    refusal: refused,
    once: true,
    run: async () => {
      const rerun = await api(`/solves/${solve.id}/rerun`, { method: "POST" });
      window.location.assign(`/solves/${rerun.id}`);
    },
  });
  const hint = h("p", { class: "hint" }, "Solves the same course and options again with today's solver and the athlete's current profile.");
  return h("div", { class: "manage" }, h("h2", null, "Solve again"), hint, again, refused);
}

// A rerun beside the solve it solved again: both finish times, the difference, and what
// changed (the API compares; this only draws).
export function rerunChanges(solve) {
  const area = h("section", { class: "rerun-changes" }, loading("what changed"));
  api(`/solves/${solve.id}/changes`).then((changes) => {
    const { original, rerun } = changes;
    const difference = changes.difference_s === null ? "–" : `${changes.difference_s > 0 ? "+" : ""}${number(changes.difference_s, 1)} s`;
    const times = table("Finish times", ["Solve", "Solver version", "Finish time"], [
      [link(`/solves/${original.solve_id}`, `Original (solve ${original.solve_id})`), original.solver_version ?? "–", duration(original.total_time_s)],
      [`This rerun (solve ${rerun.solve_id})`, rerun.solver_version ?? "–", duration(rerun.total_time_s)],
    ]);
    const changed = [
      ...(changes.solver_version_changed ? [["solver version", original.solver_version, rerun.solver_version]] : []),
      ...changes.profile_changes.map((change) => [change.key, String(change.old ?? "–"), String(change.new ?? "–")]),
    ];
    area.replaceChildren(
      h("h2", null, `Solve again of solve ${original.solve_id}`),
      times,
      h("p", null, "Difference (rerun − original): ", h("span", { class: "number rerun-difference" }, difference)),
      changed.length ? table("What changed", ["What", "Old", "New"], changed) : h("p", null, "Nothing changed: the same solver version and athlete profile."),
    );
  });
  return area;
}
