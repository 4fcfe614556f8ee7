// The overview's charts, drawn as inline SVG from numbers the page computed.
"use strict";

// Horizontal bars: rows [{label, value, max, text, colour}]; each bar's length is value / max.
function barChart(id, title, rows) {
  const labelW = 170, barW = 320, rowH = 24, width = labelW + barW + 90, height = 30 + Math.max(1, rows.length) * rowH + 8;
  const parts = [svg("text", { x: 0, y: 16, "font-size": 13, "font-weight": 600 }, title)];
  if (!rows.length) parts.push(svg("text", { x: 0, y: 44, "font-size": 12, fill: "#57606a" }, "no data yet"));
  rows.forEach((r, i) => {
    const y = 30 + i * rowH, w = r.max > 0 ? Math.max(1, (r.value / r.max) * barW) : 1;
    parts.push(svg("g", { class: "bar", "data-label": r.label, "data-value": String(r.value) },
      svg("text", { x: labelW - 6, y: y + 15, "text-anchor": "end", "font-size": 12 }, r.label),
      svg("rect", { x: labelW, y: y + 3, width: barW, height: rowH - 8, fill: "#eaeef2", rx: 3 }),
      svg("rect", { x: labelW, y: y + 3, width: w, height: rowH - 8, fill: r.colour || "#0969da", rx: 3 }),
      svg("text", { x: labelW + barW + 6, y: y + 15, "font-size": 12 }, r.text)));
  });
  return svg("svg", { id, class: "chart", width, height, viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": title }, parts);
}

function percentile(sorted, p) {
  if (!sorted.length) return null;
  const rank = Math.min(sorted.length - 1, Math.max(0, Math.ceil((p / 100) * sorted.length) - 1));
  return sorted[rank];
}

// Prometheus text format: name{labels} value, without the labels' values (the overview needs none).
function parseMetrics(text) {
  const values = new Map();
  for (const line of text.split("\n")) {
    const m = line.match(/^([a-zA-Z_:][\w:]*)(\{[^}]*\})?\s+([-+0-9.eEinfNa]+)$/);
    if (m) values.set(m[1] + (m[2] || ""), Number(m[3]));
  }
  return values;
}
