// A job's page: followed live through its SSE stream; the task text with what the extractor did
// not read marked; the plan step by step with a state view (a picture where one fits) per step;
// while its plan is improved, the plan's cost over time and its gap to the lower bound.
"use strict";

// Diagnostics whose subject is a sentence of the task (app/planning/rules): code -> mark.
const SENTENCE_MARKS = {
  unplaced_sentence: ["unread", "not read"],
  unread_goal_sentence: ["unread", "goal not read"],
  ambiguous_sentence: ["ambiguous", "ambiguous"],
  unresolved_reference: ["ambiguous", "unresolved reference"],
};
// The rules' account of every other sentence (app/planning/rules/accounting.py): its title says
// which facts it gave, or why none.
const SENTENCE_NOTES = {
  sentence_read: ["read", "read"],
  sentence_filler: ["filler", "no fact"],
};
const FINAL = ["succeeded", "failed", "cancelled"];

function lineDiff(a, b) {
  // Longest common subsequence on lines: small problem files, quadratic is fine.
  const x = a.split("\n"), y = b.split("\n");
  const n = x.length, m = y.length, L = Array.from({ length: n + 1 }, () => new Int32Array(m + 1));
  for (let i = n - 1; i >= 0; i--) for (let j = m - 1; j >= 0; j--)
    L[i][j] = x[i] === y[j] ? L[i + 1][j + 1] + 1 : Math.max(L[i + 1][j], L[i][j + 1]);
  const out = []; let i = 0, j = 0;
  while (i < n && j < m) {
    if (x[i] === y[j]) { out.push(["", x[i]]); i++; j++; }
    else if (L[i + 1][j] >= L[i][j + 1]) out.push(["del", x[i++]]); else out.push(["add", y[j++]]);
  }
  while (i < n) out.push(["del", x[i++]]);
  while (j < m) out.push(["add", y[j++]]);
  return out;
}
function diffView(before, after) {
  return el("div", { class: "diff" }, lineDiff(before, after).map(([k, t]) =>
    el("span", { class: k }, (k === "add" ? "+ " : k === "del" ? "- " : "  ") + t)));
}
function attemptCard(a, previousRevision) {
  const parts = [el("h3", {}, `#${a.seq} ${a.system} · round ${a.round} · ${a.kind} · `,
    el("span", { class: "status " + (a.outcome === "succeeded" ? "succeeded" : "failed") }, a.outcome),
    a.failure_reason ? " · " + a.failure_reason : "")];
  parts.push(el("div", { class: "muted" }, `extractor: ${a.extractor || "?"}${a.model ? " · model " + a.model : ""} · planner: ${a.planner_outcome || "not run"}`));
  if (a.failure_message) parts.push(el("p", {}, a.failure_message));
  const corroboration = corroborationView(a.corroboration);
  if (corroboration) parts.push(corroboration);
  if (a.plan_words && a.plan_words.length) parts.push(el("ol", { class: "plan" }, a.plan_words.map((w) => el("li", {}, w))));
  for (const c of a.llm_calls) parts.push(el("details", { class: "llm-call" },
    el("summary", {}, `LLM call · ${c.model} · ${c.prompt_tokens ?? "?"} + ${c.completion_tokens ?? "?"} tokens · ${(c.latency_s ?? 0).toFixed(2)} s${c.error ? " · " + c.error : ""}`),
    el("div", {}, "Prompt:"), el("pre", {}, c.messages.map((m) => `[${m.role}]\n${m.content}`).join("\n\n")),
    el("div", {}, "Response:"), el("pre", {}, c.raw_response || "(none)")));
  if (a.diagnostics.length) parts.push(el("details", { class: "diagnostics", open: "" },
    el("summary", {}, `${a.diagnostics.length} diagnostic(s)`),
    el("ul", {}, a.diagnostics.map((d) => el("li", {}, `[L${d.level} ${d.severity}] ${d.code}: ${d.message}`)))));
  if (a.revision) {
    const rev = a.revision;
    parts.push(el("details", {}, el("summary", {}, `problem revision ${rev.seq} (${rev.source})`), el("pre", {}, rev.pddl)));
    if (previousRevision && previousRevision.id !== rev.id)
      parts.push(el("details", { class: "revision-diff", open: "" },
        el("summary", {}, `diff from revision ${previousRevision.seq} to ${rev.seq}`), diffView(previousRevision.pddl, rev.pddl)));
  }
  return el("div", { class: "card attempt", "data-seq": a.seq }, parts);
}

// ---- the task text, marked --------------------------------------------------------------
function sentenceMarks(attempts) {
  const marks = [];
  for (const a of attempts) for (const d of a.diagnostics) {
    const kind = SENTENCE_MARKS[d.code] || SENTENCE_NOTES[d.code];
    const text = Array.isArray(d.subject) ? d.subject[0] : d.subject;
    if (kind && typeof text === "string" && text && !marks.some((m) => m.text === text && m.code === d.code))
      marks.push({ text, code: d.code, cls: kind[0], label: kind[1], message: d.message, problem: d.code in SENTENCE_MARKS });
  }
  // A second reading's facts the model's lacks, marked where the text states them.
  for (const a of attempts) for (const [fact, text] of Object.entries((a.corroboration || {}).stated_in || {})) {
    const mark = marks.find((m) => m.text === text && m.code === "readings_disagree");
    if (mark) mark.message += `, ${fact}`;
    else marks.push({ text, code: "readings_disagree", cls: "disagree", label: "model's reading lacks it",
      message: `the text states ${fact}; attempt #${a.seq}'s model reading lacks it`, problem: true });
  }
  return marks;
}
function corroborationView(c) {
  if (!c) return null;
  const holds = c.plan_holds === true ? "the plan holds on it" : c.plan_holds === false ? "the plan does not hold on it" : "the plan not checked on it";
  const rows = [];
  for (const part of ["goal", "init", "objects"]) for (const [side, who] of [["only_model", "only the model's"], ["only_reader", "only the text's"]])
    if (c[part][side].length) rows.push(chips(`${part}, ${who}`, c[part][side], side === "only_model" ? "del" : "add"));
  return el("div", { class: "corroboration" + (c.corroborated ? " agreed" : ""), "data-corroborated": String(c.corroborated) },
    el("div", { class: "muted" }, `second reading (${c.reader}): ${c.complete ? "complete" : "incomplete"} · ${c.agrees ? "same facts" : "facts differ"} · ${holds}`),
    ...rows);
}
function markedTask(task, marks) {
  const lower = task.toLowerCase(), ranges = [], elsewhere = [];
  for (const m of marks) {
    const at = lower.indexOf(m.text.toLowerCase());
    if (at < 0) { elsewhere.push(m); continue; }
    if (!ranges.some((r) => at < r.end && r.start < at + m.text.length)) ranges.push({ start: at, end: at + m.text.length, m });
  }
  ranges.sort((a, b) => a.start - b.start);
  const out = []; let from = 0;
  for (const r of ranges) {
    out.push(task.slice(from, r.start),
      el("mark", { class: r.m.cls, "data-code": r.m.code, title: r.m.message }, task.slice(r.start, r.end)));
    from = r.end;
  }
  out.push(task.slice(from));
  return { text: el("div", { class: "task-text", id: "task-text" }, out), elsewhere };
}

// ---- the plan and its states --------------------------------------------------------------
function planStates(plan) {
  const states = [{ facts: plan.initial_state, added: [] }];
  let now = new Map(plan.initial_state.map((f) => [factKey(f), f]));
  for (const step of plan.steps) {
    now = new Map(now);
    for (const f of step.state_change.removed) now.delete(factKey(f));
    for (const f of step.state_change.added) now.set(factKey(f), f);
    states.push({ facts: [...now.values()], added: step.state_change.added });
  }
  return states;
}
function chips(label, facts, cls) {
  if (!facts.length) return null;
  return el("div", { class: "facts " + label }, el("b", {}, label), facts.map((f) => el("span", { class: "fact " + (cls || "") }, f)));
}
function stepItem(step, select) {
  return el("li", { "data-step": step.number, onclick: () => select(step.number) },
    el("span", { class: "num" }, step.number + "."), el("span", { class: "words" }, step.text || step.pddl), " ",
    el("code", { class: "muted" }, step.pddl),
    chips("needs", step.preconditions.map((c) => c.pddl)),
    chips("adds", step.effects.add.map(factText), "add"),
    chips("deletes", step.effects.delete.map(factText), "del"));
}
// ``at``: the step shown first; ``moved`` hears of every step chosen (a re-render keeps it).
function planView(plan, at, moved) {
  const states = planStates(plan), last = plan.steps.length, seen = states.flatMap((s) => s.facts);
  const slider = el("input", { type: "range", id: "step-slider", min: 0, max: last, value: 0, "aria-label": "step" });
  const label = el("div", { id: "state-label" }), stateView = el("div", { id: "state-view" });
  const steps = el("ol", { class: "steps", id: "steps" });
  function select(k) {
    k = Math.max(0, Math.min(last, k));
    slider.value = String(k);
    moved(k);
    for (const li of steps.children) li.classList.toggle("current", Number(li.dataset.step) === k);
    label.textContent = k === 0 ? "Initial state" : `After step ${k}: ${plan.steps[k - 1].text || plan.steps[k - 1].pddl}`;
    const { facts, added } = states[k];
    const drawn = picture(plan, facts, added, seen);
    const table = factsTable(facts, added);
    stateView.replaceChildren(...(drawn ? [drawn, el("details", {}, el("summary", {}, `${facts.length} facts`), table)] : [table]));
  }
  steps.append(...plan.steps.map((s) => stepItem(s, select)));
  slider.addEventListener("input", () => select(Number(slider.value)));
  const stepper = el("div", { class: "stepper" },
    el("button", { id: "step-prev", type: "button", onclick: () => select(Number(slider.value) - 1) }, "◀"),
    slider, el("button", { id: "step-next", type: "button", onclick: () => select(Number(slider.value) + 1) }, "▶"));
  select(at);
  return el("div", { class: "card", id: "plan-card" },
    el("h3", {}, `Plan · ${last} step(s) · cost ${plan.cost}${plan.unit_cost ? " (unit cost)" : ""}`),
    el("div", { class: "plan-grid" }, steps, el("div", {}, stepper, label, stateView)));
}

// ---- the plan's cost over time (issue 29) -------------------------------------------------------
function gapText(job) {
  if (job.optimal) return `cost ${job.cost}: optimal`;
  const bound = job.lower_bound;
  if (bound === null || bound === undefined) return `cost ${job.cost}, no lower bound yet`;
  if (bound <= 0) return `cost ${job.cost}, lower bound ${bound}`;
  return `cost ${job.cost}, lower bound ${bound}: within ${Math.round((100 * (job.cost - bound)) / bound)} %`;
}
function costCard(job) {
  const improvement = job.improvement;
  if (!improvement) return job.status === "succeeded" ? el("p", { class: "muted", id: "cost-none" }, "no improvement ran: the plan is the first one found") : null;
  const born = Date.parse(job.created_at), since = (at) => Math.max(0, (Date.parse(at) - born) / 1000);
  // Before the search began the job held its first plan only, since it succeeded.
  const held = improvement.plans.length ? improvement.plans
    : [{ revision: job.plan_revision, cost: job.cost, config: job.planner_config, at: job.finished_at }];
  const points = held.map((p) => ({ t: since(p.at), cost: p.cost,
    optimal: job.optimal && p.revision === job.plan_revision,
    title: `revision ${p.revision} · cost ${p.cost} · ${p.config || "?"} · at ${since(p.at).toFixed(1)} s` }));
  const running = improvement.state === "running";
  const until = since(running || !improvement.finished_at ? new Date().toISOString() : improvement.finished_at);
  const last = held[held.length - 1];
  return el("div", { class: "card", id: "cost-card", "data-state": improvement.state },
    costChart("cost-chart", `Plan cost over time · ${held.length} plan(s)`, points, job.lower_bound, until),
    el("p", { id: "cost-gap" }, gapText(job)),
    el("div", { class: "muted" }, `improvement (${improvement.quality}, ${improvement.budget_s} s): ${running ? "searching…" : improvement.state}`,
      improvement.reason ? ` · ${improvement.reason}` : "",
      job.plan_revision > last.revision ? ` · revision ${job.plan_revision}, another plan (a replan or an accepted proposal), replaced these` : ""));
}

// ---- the page, live ---------------------------------------------------------------------------
async function showJob(id, gen, signal) {
  // planRevision: the job's plan_revision the shown plan was asked for (an improvement grows it).
  const page = { job: null, attempts: new Map(), plan: null, planError: null, planRevision: null, planLoading: false, step: 0 };
  const live = el("span", { id: "live", class: "muted" });
  function render() {
    const job = page.job, attempts = [...page.attempts.values()].sort((a, b) => a.seq - b.seq);
    let previous = null;
    const cards = attempts.map((a) => { const card = attemptCard(a, previous); if (a.revision) previous = a.revision; return card; });
    const marks = sentenceMarks(attempts), marked = markedTask(job.task, marks);
    const problems = marks.filter((m) => m.problem), unplaced = marked.elsewhere.filter((m) => m.problem);
    const legend = problems.length ? el("p", { class: "legend muted", id: "task-legend" }, `${problems.length} part(s) the extractor did not read: `,
      [...new Set(problems.map((m) => m.cls + "|" + m.label))].map((k) => el("mark", { class: k.split("|")[0] }, k.split("|")[1])), " ",
      unplaced.length ? `(${unplaced.length} in the observation: ${unplaced.map((m) => m.text).join("; ")})` : "") : null;
    let plan = null;
    if (page.plan) plan = planView(page.plan, page.step, (k) => { page.step = k; });
    else if (page.planError) plan = el("p", { class: "error" }, "plan: " + page.planError);
    else if (job.plan_words) plan = el("ol", { class: "plan", id: "plan" }, job.plan_words.map((w) => el("li", {}, w)));
    view.replaceChildren(
      el("h2", {}, "Job ", el("code", {}, job.id)),
      el("div", { class: "card" },
        el("div", {}, "status: ", el("span", { class: "status " + job.status, id: "job-status" }, job.status),
          job.system ? ` · ${job.status === "succeeded" ? "solved by" : FINAL.includes(job.status) ? "ended in" : "with"} the ${job.system} system` : "", job.failure_reason ? ` · ${job.failure_reason}` : "", " ", live),
        el("div", { class: "muted" }, `domain ${job.domain} · ${job.attempts ?? attempts.length} attempt(s) · rounds ${job.rounds_used} · created ${ago(job.created_at)}`,
          job.corroborated === null || job.corroborated === undefined ? "" : el("span", { id: "job-corroborated" },
            job.corroborated ? " · corroborated by a second reading" : " · not corroborated: the second reading was incomplete")),
        job.failure_message ? el("p", { class: "error" }, job.failure_message) : null),
      ...[costCard(job)].filter(Boolean),
      el("div", { class: "card", id: "task-card" }, el("h3", {}, "Task"), marked.text, legend),
      ...(plan ? [plan] : []), el("h3", {}, "Timeline"), ...cards);
  }
  async function loadPlan() {
    const revision = page.job.plan_revision;
    page.planLoading = true;
    try { page.plan = (await api(`/v1/jobs/${id}/plan?format=json`)).body; page.planError = null; } catch (e) { page.planError = e.message; }
    page.planLoading = false; page.planRevision = revision;
    if (gen !== generation) return;
    render();
    planChanged();
  }
  // A first plan, or a cheaper one put in place since the shown plan was read.
  function planChanged() {
    if (page.job.status === "succeeded" && !page.planLoading && page.planRevision !== page.job.plan_revision) loadPlan();
  }
  try {
    // One plain read first: an unknown job is a 404 here, before any stream is opened.
    page.job = (await api("/v1/jobs/" + id)).body;
    if (gen !== generation) return;
    render();
    live.textContent = "· following live";
    await streamEvents(`/v1/jobs/${id}/events`, (event, data) => {
      if (gen !== generation) return;
      if (event === "attempt") page.attempts.set(data.seq, data);
      else if (event === "status") page.job = data;
      else if (event === "error") page.planError = data.detail;
      else return;  // "end" says what the last status did
      render();
      planChanged();
      // A succeeded job whose plan is being improved is still followed (the stream goes on).
      if (FINAL.includes(page.job.status) && (page.job.improvement || {}).state !== "running") live.textContent = "";
    }, signal);
  } catch (e) {
    if (e.name !== "AbortError") showError(gen, e);
  }
}
