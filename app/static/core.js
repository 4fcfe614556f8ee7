// Shared by the dashboard's pages: the API key, JSON calls, SSE over fetch, element builders.
"use strict";
const view = document.getElementById("view");
const keyInput = document.getElementById("api-key");
keyInput.value = localStorage.getItem("duplex-api-key") || "";

function headers(extra) {
  const h = Object.assign({}, extra || {});
  if (keyInput.value) h["Authorization"] = "Bearer " + keyInput.value;
  return h;
}
async function failure(r) {
  const body = await r.json().catch(() => ({}));
  return new Error((body.code || r.status) + ": " + (body.detail || r.statusText));
}
async function api(path, extra, init) {
  const r = await fetch(path, Object.assign({ headers: headers(extra) }, init || {}));
  if (r.status === 304) return { notModified: true };
  if (!r.ok) throw await failure(r);
  const body = await r.json().catch(() => ({}));
  return { body, etag: r.headers.get("ETag"), status: r.status };
}
async function apiText(path) {
  const r = await fetch(path, { headers: headers() });
  if (!r.ok) throw await failure(r);
  return r.text();
}
function postJSON(path, body) {
  return api(path, { "Content-Type": "application/json" }, { method: "POST", body: JSON.stringify(body) });
}

// An EventSource cannot send the Authorization header: read the SSE stream through fetch instead.
// Reconnects after the server's retry hint until an end or error event; stops when signal aborts.
async function streamEvents(path, onEvent, signal) {
  let retry = 2000;
  for (;;) {
    const r = await fetch(path, { headers: headers({ Accept: "text/event-stream" }), signal });
    if (!r.ok) throw await failure(r);
    const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
    let buffer = "", ended = false;
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buffer += value.replace(/\r\n/g, "\n");
      let cut;
      while ((cut = buffer.indexOf("\n\n")) >= 0) {
        const frame = buffer.slice(0, cut); buffer = buffer.slice(cut + 2);
        let event = "message"; const data = [];
        for (const line of frame.split("\n")) {
          if (!line || line.startsWith(":")) continue;
          const colon = line.indexOf(":");
          const field = colon < 0 ? line : line.slice(0, colon);
          const text = colon < 0 ? "" : line.slice(colon + 1).replace(/^ /, "");
          if (field === "event") event = text; else if (field === "data") data.push(text);
          else if (field === "retry" && /^\d+$/.test(text)) retry = Number(text);
        }
        if (!data.length) continue;
        onEvent(event, JSON.parse(data.join("\n")));
        if (event === "end" || event === "error") ended = true;
      }
    }
    if (ended || signal.aborted) return;
    await new Promise((done) => setTimeout(done, retry));
    if (signal.aborted) return;
  }
}

function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") node.className = v; else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c instanceof Node ? c : String(c));
  return node;
}
const SVG_NS = "http://www.w3.org/2000/svg";
function svg(tag, attrs, ...children) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) if (v !== null && v !== undefined) node.setAttribute(k, v);
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c instanceof Node ? c : String(c));
  return node;
}
function ago(ts) { return ts ? new Date(ts).toLocaleString() : ""; }
function factText(f) { return "(" + [f.predicate, ...f.args].join(" ") + ")"; }
function factKey(f) { return [f.predicate, ...f.args].join(" "); }
