// Draws the subtask graph as SVG: one column per depth, nodes coloured by status.
const FILL = { READY_TO_EXECUTE: "#bde0fe", EXECUTING: "#ffd166", SUCCESS: "#95d5b2",
               NOT_READY: "#e0e0e0", FAILURE: "#f28482", EMERGENCY: "#ff5d8f", UNKNOWN: "#ccc" };
const W = 118, H = 34, GX = 28, GY = 10;
const NS = "http://www.w3.org/2000/svg";

function el(name, attrs, text) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

export function drawGraph(box, graph) {
  box.replaceChildren();
  if (!graph || !graph.nodes.length) { box.textContent = "(no graph yet)"; return; }
  const byId = new Map(graph.nodes.map(n => [n.id, n]));
  const depth = new Map();
  const depthOf = (n, seen = new Set()) => {
    if (depth.has(n.id)) return depth.get(n.id);
    if (seen.has(n.id)) return 0;
    seen.add(n.id);
    const ps = (n.parents || []).filter(p => byId.has(p));
    const d = ps.length ? 1 + Math.max(...ps.map(p => depthOf(byId.get(p), seen))) : 0;
    depth.set(n.id, d); return d;
  };
  const cols = [];
  for (const n of graph.nodes) { const d = depthOf(n); (cols[d] ||= []).push(n); }
  const pos = new Map();
  cols.forEach((col, d) => col.forEach((n, i) => pos.set(n.id, [d * (W + GX), i * (H + GY)])));
  const height = Math.max(...cols.map(c => c.length)) * (H + GY);
  const svg = el("svg", { width: cols.length * (W + GX), height, role: "img",
                          "aria-label": "subtask graph" });
  for (const n of graph.nodes) for (const p of n.parents || []) {
    if (!pos.has(p)) continue;
    const [x1, y1] = pos.get(p), [x2, y2] = pos.get(n.id);
    svg.append(el("line", { x1: x1 + W, y1: y1 + H / 2, x2, y2: y2 + H / 2, stroke: "#888" }));
  }
  for (const n of graph.nodes) {
    const [x, y] = pos.get(n.id);
    const g = el("g", { id: `node-${n.id}`, class: "node", "data-status": n.status,
                        "data-assignee": n.assignee || "" });
    g.append(el("rect", { x, y, width: W, height: H, rx: 5, fill: FILL[n.status] || "#ccc",
                          stroke: n.assignee ? "#222" : "#999",
                          "stroke-width": n.assignee ? 2 : 1 }));
    g.append(el("text", { x: x + 4, y: y + 13 }, `${n.id} ${n.name}`.slice(0, 22)));
    g.append(el("text", { x: x + 4, y: y + 27 },
                n.status.toLowerCase().replaceAll("_", " ") +
                (n.assignee ? ` [${n.assignee === "robot" ? "R" : "H"}]` : "")));
    g.append(el("title", {}, `${n.name}${n.notes ? " - " + n.notes : ""}`));
    svg.append(g);
  }
  box.append(svg);
}
