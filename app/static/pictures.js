// A state's picture as SVG, drawn from its facts as the domain's ``picture:`` says: blocksworld
// towers, a grid of places (visitall, floortile), grippers' rooms and balls, or any domain's
// state (objects by type, unary facts as tags, binary relations as a graph). picture() answers
// null where no picture fits.
"use strict";

function byPredicate(facts) {
  const m = new Map();
  for (const f of facts) { if (!m.has(f.predicate)) m.set(f.predicate, []); m.get(f.predicate).push(f.args); }
  return (name) => m.get(name) || [];
}
function changedNames(added) { return new Set(added.flatMap((f) => f.args)); }

// ---- blocksworld ------------------------------------------------------------------------
function blocksPicture(facts, added) {
  const of = byPredicate(facts);
  const onTable = [...of("on-table"), ...of("ontable")].map((a) => a[0]);
  const held = of("holding").map((a) => a[0]);
  if (!onTable.length && !held.length) return null;
  const above = new Map(of("on").map(([top, bottom]) => [bottom, top]));
  const towers = onTable.sort().map((base) => {
    const tower = [base]; const seen = new Set(tower);
    while (above.has(tower[tower.length - 1]) && !seen.has(above.get(tower[tower.length - 1]))) {
      const next = above.get(tower[tower.length - 1]); tower.push(next); seen.add(next);
    }
    return tower;
  });
  const W = 64, H = 34, changed = changedNames(added);
  const tallest = Math.max(1, ...towers.map((t) => t.length));
  const width = Math.max(260, towers.length * (W + 18) + 40), top = 30 + (held.length ? H + 24 : 8);
  const height = top + tallest * H + 30, floor = height - 24;
  const block = (name, x, y, on) => svg("g", { class: "block", "data-name": name, "data-on": on },
    svg("rect", { x, y, width: W, height: H - 2, rx: 4, fill: changed.has(name) ? "#ddf4ff" : "#fff8c5",
      stroke: changed.has(name) ? "#0969da" : "#9a6700", "stroke-width": changed.has(name) ? 2.5 : 1.5 }),
    svg("text", { x: x + W / 2, y: y + H / 2 + 4, "text-anchor": "middle", "font-size": 14, "font-weight": 600 }, name));
  const parts = [svg("line", { x1: 10, y1: floor, x2: width - 10, y2: floor, stroke: "#57606a", "stroke-width": 3 }),
    svg("text", { x: 12, y: floor + 17, "font-size": 11, fill: "#57606a" }, "table")];
  towers.forEach((tower, i) => tower.forEach((name, level) =>
    parts.push(block(name, 30 + i * (W + 18), floor - (level + 1) * H, level ? tower[level - 1] : "table"))));
  const armX = width - W - 30;
  parts.push(svg("line", { x1: armX + W / 2, y1: 0, x2: armX + W / 2, y2: held.length ? 30 : 22, stroke: "#24292f", "stroke-width": 3 }),
    svg("text", { x: armX + W / 2 - 8, y: 14, "text-anchor": "end", "font-size": 11, fill: "#57606a" }, held.length ? "arm" : "arm (empty)"));
  held.forEach((name) => parts.push(block(name, armX, 30, "arm")));
  return svg("svg", { class: "picture blocks", width, height, viewBox: `0 0 ${width} ${height}`, role: "img",
    "aria-label": "blocks" }, parts);
}

// ---- a grid of places ---------------------------------------------------------------------
function coordinates(name) {
  let m = name.match(/x(\d+)\D+y(\d+)$/i);
  if (m) return { col: Number(m[1]), row: Number(m[2]) };
  m = name.match(/(\d+)[-_](\d+)$/);
  return m ? { row: Number(m[1]), col: Number(m[2]) } : null;
}
function gridPicture(facts, added, seen) {
  const of = byPredicate(facts), ever = byPredicate(seen);
  const links = [...of("connected"), ...of("up"), ...of("down"), ...of("left"), ...of("right")];
  const robots = [...of("at-robot").map((a) => ["robot", a[0]]), ...of("robot-at").map((a) => [a[0], a[1]])];
  if (!links.length || !robots.length) return null;
  const cells = [...new Set([...links.flat(), ...ever("visited").map((a) => a[0]), ...ever("at-robot").map((a) => a[0]),
    ...ever("robot-at").map((a) => a[1]), ...ever("painted").map((a) => a[0]), ...ever("clear").map((a) => a[0])])];
  let place = new Map(cells.map((c) => [c, coordinates(c)]));
  const graph = [...place.values()].some((p) => p === null);
  if (graph) place = layers(cells, links, robots[0][1]);
  const rows = Math.max(...[...place.values()].map((p) => p.row)) + 1;
  // (up a b): a lies above b. Where a's row number is the larger one, row 0 is drawn at the bottom.
  const flipped = !graph && of("up").some(([a, b]) => place.get(a).row > place.get(b).row);
  const cols = Math.max(...[...place.values()].map((p) => p.col)) + 1;
  const S = graph ? 70 : 56, pad = 26, width = Math.max(260, cols * S + 2 * pad), height = rows * S + 2 * pad;
  const at = (c) => ({ x: pad + place.get(c).col * S, y: pad + (flipped ? rows - 1 - place.get(c).row : place.get(c).row) * S });
  const painted = new Map(of("painted").map(([c, colour]) => [c, colour]));
  const visited = new Set(of("visited").map((a) => a[0]));
  const changed = changedNames(added);
  const parts = [];
  if (graph) for (const [a, b] of links) {
    const p = at(a), q = at(b);
    parts.push(svg("line", { x1: p.x + S / 2 - 4, y1: p.y + S / 2 - 4, x2: q.x + S / 2 - 4, y2: q.y + S / 2 - 4, stroke: "#afb8c1" }));
  }
  for (const c of cells) {
    const { x, y } = at(c);
    const colour = painted.get(c);
    parts.push(svg("g", { class: "cell", "data-name": c, "data-visited": visited.has(c) ? "yes" : "no",
      "data-painted": colour || "" },
      svg("rect", { x, y, width: S - 8, height: S - 8, rx: graph ? 14 : 3,
        fill: colour ? paintColour(colour) : visited.has(c) ? "#aceebb" : painted.size || of("clear").length ? "#d0d7de" : "#fff",
        stroke: changed.has(c) ? "#0969da" : "#8c959f", "stroke-width": changed.has(c) ? 2.5 : 1 }),
      svg("text", { x: x + (S - 8) / 2, y: y + S - 12, "text-anchor": "middle", "font-size": 9,
        fill: colour && /black|blue|dark/.test(colour) ? "#fff" : "#57606a" }, c)));
  }
  const has = new Map(of("robot-has").map(([bot, colour]) => [bot, colour]));
  robots.forEach(([bot, c], i) => {
    const { x, y } = at(c);
    parts.push(svg("g", { class: "robot", "data-name": bot, "data-at": c },
      svg("circle", { cx: x + (S - 8) / 2 + i * 4, cy: y + (S - 8) / 2 - 6, r: 11, fill: "#0969da",
        stroke: has.has(bot) ? paintColour(has.get(bot)) : "#fff", "stroke-width": 3 }),
      svg("text", { x: x + (S - 8) / 2 + i * 4, y: y + (S - 8) / 2 - 2, "text-anchor": "middle", "font-size": 10, fill: "#fff" },
        bot === "robot" ? "R" : bot.replace(/\D/g, "") || "R")));
  });
  return svg("svg", { class: "picture grid", width, height, viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": "grid" }, parts);
}
function paintColour(name) { return CSS.supports("color", name) ? name : "#c297ff"; }
// Places named without coordinates: columns by breadth-first distance from the robot's place.
function layers(cells, links, start) {
  const next = new Map(cells.map((c) => [c, []]));
  for (const [a, b] of links) { next.get(a).push(b); next.get(b).push(a); }
  const depth = new Map([[start, 0]]), queue = [start];
  while (queue.length) { const c = queue.shift(); for (const n of next.get(c)) if (!depth.has(n)) { depth.set(n, depth.get(c) + 1); queue.push(n); } }
  let far = Math.max(0, ...depth.values());
  for (const c of cells.slice().sort()) if (!depth.has(c)) depth.set(c, ++far);
  const used = new Map(), place = new Map();
  for (const c of cells.slice().sort()) {
    const col = depth.get(c), row = used.get(col) || 0;
    used.set(col, row + 1); place.set(c, { row, col });
  }
  return place;
}

// ---- grippers -----------------------------------------------------------------------------
function grippersPicture(facts, added, seen) {
  const of = byPredicate(facts), ever = byPredicate(seen);
  const robots = of("at-robby");
  if (!robots.length) return null;
  const lying = of("at"), carried = of("carry"), free = of("free");
  const rooms = [...new Set([...ever("at-robby").map((a) => a[1]), ...ever("at").map((a) => a[1])])].sort();
  const changed = changedNames(added);
  const R = 150, width = Math.max(260, rooms.length * (R + 14) + 20), height = 200;
  const parts = [];
  rooms.forEach((room, i) => {
    const x = 14 + i * (R + 14);
    parts.push(svg("g", { class: "room", "data-name": room },
      svg("rect", { x, y: 10, width: R, height: height - 20, rx: 6, fill: "#f6f8fa", stroke: "#8c959f" }),
      svg("text", { x: x + 8, y: 28, "font-size": 12, "font-weight": 600 }, room)));
    lying.filter((a) => a[1] === room).forEach(([ball], k) => parts.push(ballShape(ball, x + 22 + (k % 4) * 34, height - 34 - Math.floor(k / 4) * 30, changed, room)));
    robots.filter((a) => a[1] === room).forEach(([bot], k) => {
      const y = 40 + k * 62;
      parts.push(svg("g", { class: "robot", "data-name": bot, "data-at": room },
        svg("rect", { x: x + 10, y, width: R - 20, height: 54, rx: 5, fill: "#ddf4ff", stroke: changed.has(bot) ? "#0969da" : "#54aeff" }),
        svg("text", { x: x + 16, y: y + 14, "font-size": 11, "font-weight": 600 }, bot)));
      const hands = [...carried.filter((c) => c[0] === bot).map((c) => [c[2], c[1]]), ...free.filter((f) => f[0] === bot).map((f) => [f[1], null])]
        .sort((a, b) => a[0].localeCompare(b[0]));
      hands.forEach(([gripper, ball], h) => {
        const gx = x + 16 + h * 62;
        parts.push(svg("text", { x: gx, y: y + 48, "font-size": 9, fill: "#57606a" }, gripper));
        if (ball) parts.push(ballShape(ball, gx + 14, y + 28, changed, bot));
      });
    });
  });
  return svg("svg", { class: "picture grippers", width, height, viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": "rooms" }, parts);
}
function ballShape(name, cx, cy, changed, where) {
  return svg("g", { class: "ball", "data-name": name, "data-at": where },
    svg("circle", { cx, cy, r: 12, fill: "#ffb77c", stroke: changed.has(name) ? "#0969da" : "#bc4c00", "stroke-width": changed.has(name) ? 2.5 : 1 }),
    svg("text", { x: cx, y: cy + 3, "text-anchor": "middle", "font-size": 8 }, name));
}

// ---- any domain: objects by type, unary facts as tags, binary relations as a graph ----------
const STATE_MAX_OBJECTS = 60;  // past this a graph is unreadable: the facts table stays
function statePicture(objects, facts, added) {
  if (!objects.length || objects.length > STATE_MAX_OBJECTS) return null;
  const changed = changedNames(added), fresh = new Set(added.map(factKey));
  const types = [...new Set(objects.map((o) => o.type))];
  const tags = new Map(objects.map((o) => [o.name, []]));
  const relations = [], general = [];
  for (const f of facts) {
    if (f.args.length === 1 && tags.has(f.args[0])) tags.get(f.args[0]).push(f);
    else if (f.args.length === 2 && tags.has(f.args[0]) && tags.has(f.args[1]) && f.args[0] !== f.args[1]) relations.push(f);
    else if (f.args.length === 0) general.push(f);
  }
  const W = 150, LINE = 13, GAP = 26, COL = W + 70, top = 34 + (general.length ? LINE + 10 : 0);
  const place = new Map(), heights = new Map();
  const columns = types.map((type) => objects.filter((o) => o.type === type));
  columns.forEach((column, c) => {
    let y = top + 18;
    for (const o of column) {
      const h = 22 + tags.get(o.name).length * LINE;
      place.set(o.name, { x: 20 + c * COL, y }); heights.set(o.name, h); y += h + GAP;
    }
  });
  const width = Math.max(260, 40 + types.length * COL - 70 + W);
  const height = Math.max(...[...place.keys()].map((n) => place.get(n).y + heights.get(n))) + 20;
  const parts = [];
  if (general.length) parts.push(svg("text", { class: "general", x: 20, y: 22, "font-size": 11 },
    general.map((f) => f.predicate).join(" · ")));
  types.forEach((type, c) => parts.push(svg("text", { x: 20 + c * COL, y: top + 6, "font-size": 11, fill: "#57606a",
    "font-weight": 600 }, type)));
  // Edges first, so that the objects are drawn over them; each named at its middle.
  for (const f of relations) {
    const [a, b] = f.args, p = place.get(a), q = place.get(b);
    const x1 = p.x + W / 2, y1 = p.y + 11, x2 = q.x + W / 2, y2 = q.y + 11;
    const isNew = fresh.has(factKey(f));
    parts.push(svg("g", { class: "relation", "data-predicate": f.predicate, "data-from": a, "data-to": b },
      svg("line", { x1, y1, x2, y2, stroke: isNew ? "#0969da" : "#afb8c1", "stroke-width": isNew ? 2 : 1 }),
      svg("text", { x: (x1 + x2) / 2, y: (y1 + y2) / 2 - 3, "text-anchor": "middle", "font-size": 9,
        fill: isNew ? "#0969da" : "#57606a" }, f.predicate)));
  }
  for (const o of objects) {
    const { x, y } = place.get(o.name), own = tags.get(o.name);
    parts.push(svg("g", { class: "object", "data-name": o.name, "data-type": o.type },
      svg("rect", { x, y, width: W, height: heights.get(o.name), rx: 5, fill: changed.has(o.name) ? "#ddf4ff" : "#f6f8fa",
        stroke: changed.has(o.name) ? "#0969da" : "#8c959f", "stroke-width": changed.has(o.name) ? 2 : 1 }),
      svg("text", { x: x + 8, y: y + 15, "font-size": 12, "font-weight": 600 }, o.name),
      own.map((f, k) => svg("text", { class: "tag", "data-predicate": f.predicate, x: x + 12, y: y + 15 + (k + 1) * LINE,
        "font-size": 10, fill: fresh.has(factKey(f)) ? "#0969da" : "#57606a" }, f.predicate))));
  }
  return svg("svg", { class: "picture state", width, height, viewBox: `0 0 ${width} ${height}`, role: "img",
    "aria-label": "state" }, parts);
}

// The picture the domain names (the plan's ``picture``); one whose predicates a state lacks
// falls back to the state view. ``seen``: every fact of every state of the plan, so that a
// room or cell empty now is still drawn.
function picture(plan, facts, added, seen) {
  const named = { blocks: () => blocksPicture(facts, added), grid: () => gridPicture(facts, added, seen),
    rooms: () => grippersPicture(facts, added, seen) }[plan.picture];
  return (named && named()) || statePicture(plan.objects || [], facts, added);
}

function factsTable(facts, added) {
  const fresh = new Set(added.map(factKey));
  const sorted = facts.slice().sort((a, b) => factKey(a).localeCompare(factKey(b)));
  return el("table", { class: "facts-table" }, sorted.map((f) =>
    el("tr", { class: fresh.has(factKey(f)) ? "added" : null }, el("td", {}, factText(f)))));
}
