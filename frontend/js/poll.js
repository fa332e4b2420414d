// Following a job, or a list of them, while it runs: ask again every `everyMs` while
// `going(answer)` holds, and show each new answer. The caller shows the first one itself.

export const POLL_MS = 1000;

export const wait = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// `read()` the next answer while `going(answer)`; `shown(answer)` draws each new one. Stops
// early, with the last answer, once `alive()` is false (the page shows another screen).
export async function poll(first, { read, going, shown = () => {}, everyMs = POLL_MS, alive = () => true }) {
  let answer = first;
  while (going(answer)) {
    await wait(everyMs);
    if (!alive()) return answer;
    answer = await read();
    if (!alive()) return answer;
    shown(answer);
  }
  return answer;
}

// A job that is still to finish: queued for a worker or running on one.
export const isUnderWay = (job) => job.status === "queued" || job.status === "running";
