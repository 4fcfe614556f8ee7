// The dashboard's charts, drawn as inline SVG from numbers the page computed.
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

// A step line of cost over seconds: points [{t, cost, optimal, title}] in time order, each cost
// held until the next point (the last until ``until``); ``bound`` draws a dashed floor.
function costChart(id, title, points, bound, until) {
  const left = 44, top = 26, plotW = 440, plotH = 150, width = left + plotW + 16, height = top + plotH + 30;
  const end = Math.max(until, ...points.map((p) => p.t), 0.001);
  const high = Math.max(...points.map((p) => p.cost), bound ?? 0, 1);
  // From zero: the drop from the first plan reads at its true size.
  const x = (t) => left + (t / end) * plotW, y = (c) => top + plotH - (c / high) * plotH;
  let path = "";
  points.forEach((p, i) => { path += i ? ` H ${x(p.t)} V ${y(p.cost)}` : `M ${x(p.t)} ${y(p.cost)}`; });
  path += ` H ${x(end)}`;
  const parts = [svg("text", { x: 0, y: 16, "font-size": 13, "font-weight": 600 }, title),
    svg("line", { x1: left, y1: top + plotH, x2: left + plotW, y2: top + plotH, stroke: "#8c959f" }),
    svg("line", { x1: left, y1: top, x2: left, y2: top + plotH, stroke: "#8c959f" }),
    svg("text", { x: left - 6, y: top + 4, "text-anchor": "end", "font-size": 11 }, String(high)),
    svg("text", { x: left - 6, y: top + plotH + 4, "text-anchor": "end", "font-size": 11 }, "0"),
    svg("text", { x: left, y: top + plotH + 16, "font-size": 11 }, "0 s"),
    svg("text", { x: left + plotW, y: top + plotH + 16, "text-anchor": "end", "font-size": 11 }, `${end.toFixed(1)} s`),
    svg("text", { x: left + plotW / 2, y: top + plotH + 28, "text-anchor": "middle", "font-size": 11, fill: "#57606a" }, "since the job was created")];
  if (bound !== null && bound !== undefined) parts.push(svg("g", { class: "lower-bound", "data-value": String(bound) },
    svg("line", { x1: left, y1: y(bound), x2: left + plotW, y2: y(bound), stroke: "#9a6700", "stroke-dasharray": "5 4" }),
    svg("text", { x: left + plotW, y: y(bound) - 4, "text-anchor": "end", "font-size": 11, fill: "#9a6700" }, `lower bound ${bound}`)));
  parts.push(svg("path", { d: path, fill: "none", stroke: "#0969da", "stroke-width": 2 }));
  for (const p of points) parts.push(svg("circle", { class: "point" + (p.optimal ? " optimal" : ""), cx: x(p.t), cy: y(p.cost),
    r: p.optimal ? 6 : 4, fill: p.optimal ? "#1a7f37" : "#0969da", "data-cost": String(p.cost), "data-t": p.t.toFixed(3) },
    svg("title", {}, p.title)));
  const last = points[points.length - 1];
  if (last && last.optimal) parts.push(svg("text", { x: x(last.t) + 8, y: y(last.cost) - 8, "font-size": 11, fill: "#1a7f37" }, "optimal"));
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
