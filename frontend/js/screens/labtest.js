import { api } from "../api.js";
import { h, keyValues, link, loading, show } from "../dom.js";
import { when } from "../format.js";
import { statusTag } from "./parts.js";
import { TEST_KINDS } from "./athlete.js";

export async function testPage({ id }) {
  show("Lab test", h("h1", null, `Test ${id}`), loading("the test"));
  const test = await api(`/tests/${id}`);
  const athlete = await api(`/athletes/${test.athlete_id}`);
  const kind = (TEST_KINDS.find(([value]) => value === test.kind) || [null, test.kind])[1];
  show(
    `Test ${id}`,
    h("p", { class: "breadcrumbs" }, link("/", "Home"), " › ", link(`/athletes/${athlete.id}`, athlete.name), ` › Test ${id}`),
    h("h1", null, `${kind}: ${test.filename}`),
    keyValues([
      ["Status", statusTag(test.status)],
      ["Uploaded", when(test.created_at)],
      ["Finished", when(test.finished_at)],
    ]),
    test.error ? h("p", { class: "problem-detail" }, test.error) : null,
    test.warnings.length ? h("ul", { class: "warnings" }, test.warnings.map((w) => h("li", null, w))) : null,
  );
}
