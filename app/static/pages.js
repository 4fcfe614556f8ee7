// The pages: the job list, a new task, a job (live through SSE), the overview; and the router.
"use strict";
// A change event also comes when the field loses focus: reload the page only for a new key.
keyInput.addEventListener("change", () => {
  if (keyInput.value === (localStorage.getItem("duplex-api-key") || "")) return;
  localStorage.setItem("duplex-api-key", keyInput.value);
  route();
});
document.getElementById("nav-jobs").addEventListener("click", (e) => { e.preventDefault(); location.hash = ""; });

let timer = null;
let stream = null;
// Bumped on every navigation: an answer that comes after the person moved on must not render.
let generation = 0;
function showError(gen, e) { if (gen === generation) view.replaceChildren(el("p", { class: "error" }, String(e.message))); }

// ---- job list --------------------------------------------------------------------------
async function showJobs(gen) {
  try {
    const { body } = await api("/v1/jobs?limit=50");
    if (gen !== generation) return;
    const rows = body.items.map((j) => el("tr", { class: "job", "data-id": j.id, onclick: () => { location.hash = "job=" + j.id; } },
      el("td", {}, el("code", {}, j.id.slice(0, 10))),
      el("td", {}, j.domain),
      el("td", { class: "status " + j.status }, j.status),
      el("td", {}, j.system || ""),
      el("td", {}, j.failure_reason || ""),
      el("td", { class: "muted" }, ago(j.created_at)),
      el("td", {}, j.task.length > 90 ? j.task.slice(0, 90) + "…" : j.task)));
    view.replaceChildren(el("h2", {}, "Recent jobs"),
      rows.length ? el("table", { id: "jobs" }, el("tr", {}, ["job", "domain", "status", "system", "failure", "created", "task"].map((h) => el("th", {}, h))), rows)
                  : el("p", { class: "muted", id: "no-jobs" }, "No jobs yet. POST /v1/plans, or ", el("a", { href: "#new" }, "submit a task"), "."));
  } catch (e) { showError(gen, e); }
}

// ---- a new task ---------------------------------------------------------------------------
async function showNew(gen) {
  let domains;
  try { domains = (await api("/v1/domains")).body.items; } catch (e) { showError(gen, e); return; }
  if (gen !== generation) return;
  const picker = el("select", { id: "domain" }, domains.map((d) => el("option", { value: d.id }, `${d.title} (${d.id})`)));
  const description = el("p", { id: "domain-description", class: "muted" });
  const example = el("pre", { id: "example-task", class: "wrap" });
  const useExample = el("button", { id: "use-example", type: "button" }, "Use this example");
  const task = el("textarea", { id: "task", rows: 9, placeholder: "The task in plain language" });
  const observation = el("textarea", { id: "observation", rows: 3, placeholder: "Optional: what the robot sees, as text or JSON (extraction facts or a scene graph)" });
  const submit = el("button", { id: "submit", class: "primary", type: "submit" }, "Plan it");
  const error = el("p", { id: "submit-error", class: "error" });
  async function describe() {
    const chosen = domains.find((d) => d.id === picker.value);
    description.textContent = chosen ? chosen.description : "";
    example.textContent = "…";
    try {
      const { body } = await api("/v1/domains/" + encodeURIComponent(picker.value));
      if (gen === generation && body.id === picker.value) example.textContent = body.example.task;
    } catch (e) { example.textContent = String(e.message); }
  }
  picker.addEventListener("change", describe);
  useExample.addEventListener("click", () => { task.value = example.textContent; });
  const form = el("form", { id: "new-task" }, el("label", { for: "domain" }, "Domain"), picker, description,
    el("div", { class: "card" }, el("h3", {}, "Worked example"), example, useExample),
    el("label", { for: "task" }, "Task"), task, el("label", { for: "observation" }, "Observation (optional)"), observation,
    el("p", {}, submit), error);
  form.addEventListener("submit", async (e) => {
    e.preventDefault();
    error.textContent = "";
    const body = { domain: picker.value, task: task.value };
    const seen = observation.value.trim();
    if (seen) {
      if (seen.startsWith("{")) {
        try { body.observation = JSON.parse(seen); } catch (err) { error.textContent = "the observation is not valid JSON: " + err.message; return; }
      } else body.observation = seen;
    }
    submit.disabled = true; submit.textContent = "Submitting…";
    try {
      const { body: job } = await postJSON("/v1/plans", body);
      location.hash = "job=" + job.id;
    } catch (err) { error.textContent = String(err.message); submit.disabled = false; submit.textContent = "Plan it"; }
  });
  view.replaceChildren(el("h2", {}, "New task"), el("div", { class: "card" }, form));
  if (domains.length) describe();
}

// ---- overview -----------------------------------------------------------------------------
const SYSTEM_COLOURS = { fast: "#1a7f37", slow: "#8250df" };
async function showOverview(gen) {
  const jobs = [];
  let metrics = null, metricsError = null;
  try {
    let cursor = null;
    for (let page = 0; page < 5; page++) {
      const { body } = await api("/v1/jobs?limit=200" + (cursor ? "&cursor=" + encodeURIComponent(cursor) : ""));
      jobs.push(...body.items);
      cursor = body.next_cursor;
      if (!cursor) break;
    }
  } catch (e) { showError(gen, e); return; }
  try { metrics = parseMetrics(await apiText("/metrics")); } catch (e) { metricsError = e.message; }
  if (gen !== generation) return;
  const final = jobs.filter((j) => ["succeeded", "failed", "cancelled"].includes(j.status));
  const groups = new Map();
  for (const j of final) {
    const key = `${j.domain} · ${j.system || "none"}`;
    const g = groups.get(key) || { ok: 0, all: 0, system: j.system };
    g.all++; if (j.status === "succeeded") g.ok++;
    groups.set(key, g);
  }
  const successRows = [...groups.entries()].sort().map(([label, g]) => ({
    label, value: g.ok / g.all, max: 1, colour: SYSTEM_COLOURS[g.system], text: `${Math.round((100 * g.ok) / g.all)}% (${g.ok}/${g.all})` }));
  const latencies = (system) => final.filter((j) => j.finished_at && j.created_at && (!system || j.system === system))
    .map((j) => (Date.parse(j.finished_at) - Date.parse(j.created_at)) / 1000).sort((a, b) => a - b);
  const latencyRows = [];
  for (const [name, system] of [["all", null], ["fast", "fast"], ["slow", "slow"]]) {
    const xs = latencies(system);
    if (!xs.length) continue;
    for (const p of [50, 90, 99]) latencyRows.push({ label: `${name} p${p} (n=${xs.length})`, value: percentile(xs, p), colour: SYSTEM_COLOURS[system] });
  }
  const slowest = Math.max(0, ...latencyRows.map((r) => r.value));
  for (const r of latencyRows) { r.max = slowest; r.text = r.value.toFixed(2) + " s"; }
  const queueRows = [];
  if (metrics) {
    const names = [["queue depth", "duplex_queue_depth"], ["queued", "duplex_jobs_queued"], ["running", "duplex_jobs_running"]];
    for (const [label, name] of names) queueRows.push({ label, value: metrics.get(name) || 0, colour: "#9a6700" });
    const most = Math.max(1, ...queueRows.map((r) => r.value));
    for (const r of queueRows) { r.max = most; r.text = String(r.value); }
  }
  const succeeded = final.filter((j) => j.status === "succeeded").length;
  const kpi = (id, label, value) => el("div", { class: "kpi", id }, el("b", {}, value), label);
  view.replaceChildren(el("h2", {}, "Overview"),
    el("div", { class: "card kpis" }, kpi("kpi-jobs", "jobs", String(jobs.length)),
      kpi("kpi-success", "succeeded of final", final.length ? `${Math.round((100 * succeeded) / final.length)}%` : "–"),
      kpi("kpi-queue", "queue depth", metrics && metrics.has("duplex_queue_depth") ? String(metrics.get("duplex_queue_depth")) : "–")),
    el("div", { class: "charts" },
      el("div", { class: "card" }, barChart("chart-success", "Success rate by domain and system", successRows)),
      el("div", { class: "card" }, barChart("chart-latency", "Latency, submission to final (percentiles)", latencyRows)),
      el("div", { class: "card" }, metrics ? barChart("chart-queue", "Queue (from /metrics)", queueRows)
        : el("p", { class: "error" }, "/metrics: " + metricsError))),
    el("p", { class: "muted" }, `From the ${jobs.length} most recent jobs (GET /v1/jobs) and /metrics.`));
}

// ---- router -------------------------------------------------------------------------------
function route() {
  if (timer) clearInterval(timer);
  timer = null;
  if (stream) stream.abort();
  stream = null;
  const gen = ++generation;
  const m = location.hash.match(/^#job=([0-9a-f]+)$/);
  if (m) { stream = new AbortController(); showJob(m[1], gen, stream.signal); }
  else if (location.hash === "#new") showNew(gen);
  else if (location.hash === "#overview") showOverview(gen);
  else { timer = setInterval(() => showJobs(gen), 2000); showJobs(gen); }
}
window.addEventListener("hashchange", route);
route();
