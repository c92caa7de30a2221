// Hand-drawn SVG charts: line charts of training metrics, the stage graph, and the
// grouped bar charts of the paper's Figure 3. Shapes carry text labels or patterns, so
// nothing depends on colour alone.
const NS = "http://www.w3.org/2000/svg";

export function svg(tag, attrs = {}, ...children) {
  const node = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) node.setAttribute(k, v);
  for (const c of children.flat()) if (c !== undefined && c !== null && c !== false)
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}

// The width in pixels of `text` in the page's font at `size` px (canvas text metrics, so
// labels can be laid out before the chart is in the document).
let measureContext = null;
export function textWidth(text, size, weight = 400) {
  measureContext ||= document.createElement("canvas").getContext("2d");
  const family = getComputedStyle(document.body).fontFamily || "sans-serif";
  measureContext.font = `${weight} ${size}px ${family}`;
  return measureContext.measureText(String(text)).width;
}

// About `count` round tick values covering [lo, hi].
export function niceTicks(lo, hi, count = 5) {
  if (!(hi > lo)) { const d = Math.abs(lo) || 1; lo -= d / 2; hi += d / 2; }
  const raw = (hi - lo) / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map((f) => f * mag).find((s) => s >= raw) || 10 * mag;
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(Number(t.toPrecision(12)));
  return ticks;
}

function formatTick(v) {
  const a = Math.abs(v);
  if (a >= 1e6) return `${+(v / 1e6).toPrecision(3)}M`;
  if (a >= 1e4) return `${+(v / 1e3).toPrecision(3)}k`;
  if (a !== 0 && a < 1e-2) return v.toExponential(0);
  return String(+v.toPrecision(4));
}

// The axes of a chart of the values xs against ys in a w x h plot area inside margins m:
// round ticks covering the data (about `ticks` a side), horizontal grid lines, tick
// labels, the x axis named `xLabel`. Returns the scales X(x), Y(y) and the axes' group.
function axes(xs, ys, m, w, h, { ticks = 5, xLabel = "step" } = {}) {
  const xt = niceTicks(Math.min(...xs), Math.max(...xs), ticks), yt = niceTicks(Math.min(...ys), Math.max(...ys), ticks);
  const x0 = Math.min(xt[0], ...xs), x1 = Math.max(xt[xt.length - 1], ...xs);
  const y0 = Math.min(yt[0], ...ys), y1 = Math.max(yt[yt.length - 1], ...ys);
  const X = (x) => m.left + (x1 > x0 ? (x - x0) / (x1 - x0) : 0.5) * w;
  const Y = (y) => m.top + h - (y1 > y0 ? (y - y0) / (y1 - y0) : 0.5) * h;
  const group = svg("g", { "font-size": 11 });
  for (const t of yt) {
    group.append(svg("line", { x1: m.left, x2: m.left + w, y1: Y(t), y2: Y(t), stroke: "#e3e6ec" }));
    group.append(svg("text", { x: m.left - 5, y: Y(t) + 4, "text-anchor": "end" }, formatTick(t)));
  }
  for (const t of xt) group.append(svg("text", { x: X(t), y: m.top + h + 15, "text-anchor": "middle" }, formatTick(t)));
  group.append(svg("text", { x: m.left + w, y: m.top + h + 28, "text-anchor": "end", "font-size": 10, fill: "#5b6475" }, xLabel));
  group.append(svg("line", { x1: m.left, x2: m.left + w, y1: m.top + h, y2: m.top + h, stroke: "#5b6475" }));
  group.append(svg("line", { x1: m.left, x2: m.left, y1: m.top, y2: m.top + h, stroke: "#5b6475" }));
  return { X, Y, group };
}

// One metric over steps. points: [[step, value], ...].
export function lineChart(title, points, { width = 340, height = 190 } = {}) {
  const m = { left: 52, right: 12, top: 24, bottom: 30 };
  const w = width - m.left - m.right, h = height - m.top - m.bottom;
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img",
                            "aria-label": `${title}: ${points.length} points` });
  root.append(svg("text", { x: m.left, y: 15, "font-size": 13, "font-weight": 600 }, title));
  const finite = points.filter((p) => Number.isFinite(p[1]));
  if (!finite.length) {
    root.append(svg("text", { x: width / 2, y: height / 2, "text-anchor": "middle", "font-size": 12, fill: "#5b6475" }, "no data yet"));
    return root;
  }
  const { X, Y, group } = axes(finite.map((p) => p[0]), finite.map((p) => p[1]), m, w, h, { ticks: 4 });
  root.append(group);
  // Thin long series so the path stays light: keep about one point per pixel.
  const stride = Math.max(1, Math.floor(finite.length / w));
  const kept = finite.filter((_, i) => i % stride === 0 || i === finite.length - 1);
  const d = kept.map((p, i) => `${i ? "L" : "M"}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join("");
  root.append(svg("path", { d, fill: "none", stroke: "#2357c6", "stroke-width": 1.6 }));
  const last = finite[finite.length - 1];
  root.append(svg("circle", { cx: X(last[0]), cy: Y(last[1]), r: 2.5, fill: "#2357c6" }));
  root.append(svg("text", { x: m.left + w, y: 15, "text-anchor": "end", "font-size": 11, fill: "#5b6475" },
                  `last ${formatTick(last[1])} @ ${formatTick(last[0])}`));
  return root;
}

const STAGE_FILL = { pending: "#ffffff", queued: "#ffffff", running: "#e7eefc", done: "#e5f4ea",
                     failed: "#fbe4e2", cancelled: "#fbf0dc", blocked: "#f3e3e3", interrupted: "#fbf0dc" };
const STAGE_STROKE = { pending: "#8a93a3", queued: "#8a93a3", running: "#2357c6", done: "#1b7f3b",
                       failed: "#b3261e", cancelled: "#8a5a00", blocked: "#b3261e", interrupted: "#8a5a00" };
const STAGE_SYMBOL = { pending: "\u25CB", queued: "\u25CB", running: "\u25B6", done: "\u2713", failed: "\u2717",
                       cancelled: "\u25A0", blocked: "\u2298", interrupted: "\u25A0" };

// "policy/simple-shapes/gw/full/attr/ppo/s0" -> ["policy", "gw full attr ppo s0"]; the
// environment is left out when the experiment has only one.
function stageLines(stage, singleEnv) {
  const parts = String(stage.label || stage.id).split("/");
  const rest = parts.slice(1).filter((p, i) => !(singleEnv && i === 0));
  return [parts[0], rest.join(" ")];
}

function depthsOf(stages) {
  const byId = new Map(stages.map((s) => [s.id, s]));
  const depth = new Map();
  const visit = (s, seen) => {
    if (depth.has(s.id)) return depth.get(s.id);
    if (seen.has(s.id)) return 0;
    seen.add(s.id);
    let d = 0;
    for (const dep of s.deps || []) if (byId.has(dep)) d = Math.max(d, visit(byId.get(dep), seen) + 1);
    depth.set(s.id, d);
    return d;
  };
  stages.forEach((s) => visit(s, new Set()));
  return depth;
}

function pickable(node, id, onSelect) {
  const pick = () => onSelect && onSelect(id);
  node.addEventListener("click", pick);
  node.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); pick(); } });
  return node;
}

// The stage DAG in columns by depth (longest path from a root), edges from each
// dependency. stages: [{id, label, status, progress, deps}]. onSelect(id) on click.
// Big experiments (the paper preset has hundreds of stages) get compact cells.
export function stageGraph(stages, selected, onSelect) {
  const depth = depthsOf(stages);
  const columns = [];
  for (const s of stages) (columns[depth.get(s.id)] ||= []).push(s);
  const envs = new Set(stages.map((s) => String(s.label || "").split("/")[1]).filter(Boolean));
  const singleEnv = envs.size <= 1;
  const maxRows = Math.max(...columns.map((c) => (c ? c.length : 0)), 1);
  if (maxRows <= 14) return fullGraph(stages, columns, selected, onSelect, singleEnv, maxRows);
  // Compact: one block per stage kind, in pipeline order (the kind's smallest depth).
  const kinds = new Map();
  for (const s of stages) {
    const kind = stageLines(s, singleEnv)[0];
    if (!kinds.has(kind)) kinds.set(kind, { depth: Infinity, stages: [] });
    const k = kinds.get(kind);
    k.depth = Math.min(k.depth, depth.get(s.id));
    k.stages.push(s);
  }
  const blocks = [...kinds.entries()].sort((a, b) => a[1].depth - b[1].depth).map(([kind, k]) => ({ kind, col: k.stages }));
  return compactGraph(blocks, selected, onSelect);
}

function fullGraph(stages, columns, selected, onSelect, singleEnv, rows) {
  const nodeW = 164, nodeH = 58, gapX = 30, gapY = 10;
  const width = columns.length * (nodeW + gapX) - gapX + 20, height = rows * (nodeH + gapY) + 10;
  const pos = new Map();
  // Column by column, order nodes by the mean height of their inputs (barycentre
  // heuristic) so that edges cross less.
  columns.forEach((col, i) => {
    const ys = (s) => (s.deps || []).map((d) => pos.get(d)).filter(Boolean).map((p) => p.y);
    const key = (s) => { const y = ys(s); return y.length ? y.reduce((a, b) => a + b, 0) / y.length : Infinity; };
    const ordered = i ? [...(col || [])].map((s, j) => [key(s), j, s]).sort((a, b) => a[0] - b[0] || a[1] - b[1]).map((x) => x[2]) : (col || []);
    const offset = ((rows - ordered.length) * (nodeH + gapY)) / 2;
    ordered.forEach((s, j) => pos.set(s.id, { x: 10 + i * (nodeW + gapX), y: 5 + offset + j * (nodeH + gapY) }));
  });
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img",
                            "aria-label": `stage graph, ${stages.length} stages` });
  root.append(svg("defs", {}, svg("marker", { id: "arrow", viewBox: "0 0 8 8", refX: 8, refY: 4, markerWidth: 7, markerHeight: 7, orient: "auto" },
                                  svg("path", { d: "M0,0L8,4L0,8z", fill: "#8a93a3" }))));
  for (const s of stages) for (const dep of s.deps || []) {
    const a = pos.get(dep), b = pos.get(s.id);
    if (!a || !b) continue;
    const x1 = a.x + nodeW, y1 = a.y + nodeH / 2, x2 = b.x, y2 = b.y + nodeH / 2, mx = (x1 + x2) / 2;
    root.append(svg("path", { d: `M${x1},${y1}C${mx},${y1} ${mx},${y2} ${x2 - 1},${y2}`, fill: "none",
                              stroke: "#8a93a3", "stroke-width": 1.1, "marker-end": "url(#arrow)" }));
  }
  for (const s of stages) {
    const p = pos.get(s.id), status = s.status || "pending";
    const [title, detail] = stageLines(s, singleEnv);
    const short = detail.length > 25 ? `${detail.slice(0, 24)}\u2026` : detail;
    const pct = Math.round(Math.max(0, Math.min(1, s.progress || 0)) * 100);
    const g = svg("g", { class: `node${s.id === selected ? " selected" : ""}`, transform: `translate(${p.x},${p.y})`,
                         tabindex: 0, role: "button", "data-stage": s.id, "data-status": status,
                         "aria-label": `${s.label || s.id}: ${status} ${pct}%` },
                  svg("title", {}, `${s.label || s.id} \u2014 ${status}, ${pct}%${s.cached ? " (cached)" : ""}${s.job ? `\n${s.job}` : ""}${s.error ? `\n${s.error}` : ""}`),
                  svg("rect", { class: "box", width: nodeW, height: nodeH, rx: 5, fill: STAGE_FILL[status] || "#fff",
                                stroke: STAGE_STROKE[status] || "#8a93a3", "stroke-width": 1.4,
                                "stroke-dasharray": status === "pending" || status === "queued" ? "4 3" : null }),
                  svg("text", { x: 8, y: 15, "font-size": 12, "font-weight": 700 }, title),
                  svg("text", { x: 8, y: 29, "font-size": 11, fill: "#39414f" }, short),
                  svg("text", { x: 8, y: 44, "font-size": 11, fill: "#39414f" }, `${STAGE_SYMBOL[status] || ""} ${status}${s.cached ? " (cached)" : ""}`),
                  svg("text", { x: nodeW - 8, y: 44, "font-size": 11, "text-anchor": "end", fill: "#39414f" }, `${pct}%`),
                  svg("rect", { x: 8, y: 49, width: nodeW - 16, height: 4, fill: "#e3e6ec" }),
                  svg("rect", { x: 8, y: 49, width: ((nodeW - 16) * pct) / 100, height: 4, fill: STAGE_STROKE[status] || "#2357c6" }));
    root.append(pickable(g, s.id, onSelect));
  }
  return root;
}

// One block per stage kind: a heading with counts by status, then a grid of small
// cells, each with its status symbol; hover for the name, click to pick.
function compactGraph(groups, selected, onSelect) {
  const cell = 17, perColumn = 24, gapX = 34, head = 34;
  const blocks = groups.map((g) => {
    const cols = Math.ceil(g.col.length / perColumn);
    return { ...g, cols, w: Math.max(cols * cell, 92) };
  });
  const width = blocks.reduce((a, b) => a + b.w + gapX, 10), height = head + perColumn * cell + 10;
  const total = groups.reduce((a, g) => a + g.col.length, 0);
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img",
                            "aria-label": `stage graph, ${total} stages of ${groups.length} kinds` });
  let x = 10;
  blocks.forEach((b, i) => {
    const count = (...st) => b.col.filter((s) => st.includes(s.status)).length;
    root.append(svg("text", { x, y: 13, "font-size": 12, "font-weight": 700 }, `${b.kind} \u00D7${b.col.length}`));
    root.append(svg("text", { x, y: 27, "font-size": 10.5, fill: "#39414f" },
                    `${count("done")}\u2713 ${count("running")}\u25B6 ${count("failed", "blocked")}\u2717`));
    if (i) root.append(svg("text", { x: x - gapX / 2, y: head + 60, "text-anchor": "middle", "font-size": 16, fill: "#8a93a3" }, "\u2192"));
    b.col.forEach((s, j) => {
      const cx = x + Math.floor(j / perColumn) * cell, cy = head + (j % perColumn) * cell, status = s.status || "pending";
      const g = svg("g", { class: `node${s.id === selected ? " selected" : ""}`, tabindex: 0, role: "button",
                           "data-stage": s.id, "data-status": status, "aria-label": `${s.label || s.id}: ${status}` },
                    svg("title", {}, `${s.label || s.id} \u2014 ${status}, ${Math.round((s.progress || 0) * 100)}%${s.job ? `\n${s.job}` : ""}${s.error ? `\n${s.error}` : ""}`),
                    svg("rect", { class: "box", x: cx, y: cy, width: cell - 2, height: cell - 2, rx: 2, fill: STAGE_FILL[status] || "#fff",
                                  stroke: STAGE_STROKE[status] || "#8a93a3", "stroke-width": s.id === selected ? 2.5 : 1 }),
                    svg("text", { x: cx + (cell - 2) / 2, y: cy + 11.5, "text-anchor": "middle", "font-size": 10, fill: STAGE_STROKE[status] || "#333" },
                        STAGE_SYMBOL[status] || "?"));
      root.append(pickable(g, s.id, onSelect));
    });
    x += b.w + gapX;
  });
  return root;
}

// A chart as a standalone SVG document: the page's CSS (text colour, font) written into it.
export function svgMarkup(node) {
  const copy = node.cloneNode(true);
  copy.setAttribute("xmlns", NS);
  const family = getComputedStyle(document.body).fontFamily || "sans-serif";
  copy.setAttribute("font-family", family);
  const ink = getComputedStyle(document.documentElement).getPropertyValue("--ink").trim() || "#1d2330";
  for (const t of copy.querySelectorAll("text")) if (!t.getAttribute("fill")) t.setAttribute("fill", ink);
  const vb = (node.getAttribute("viewBox") || "").split(/\s+/).map(Number);
  if (vb.length === 4) { copy.setAttribute("width", vb[2]); copy.setAttribute("height", vb[3]); }
  copy.insertBefore(svg("rect", { width: "100%", height: "100%", fill: "#ffffff" }), copy.firstChild);
  return `<?xml version="1.0" encoding="UTF-8"?>\n${new XMLSerializer().serializeToString(copy)}`;
}

export function svgBlob(node) { return new Blob([svgMarkup(node)], { type: "image/svg+xml" }); }

// The chart rasterised at `scale` times its size (a data: image, which the CSP allows).
export async function pngBlob(node, scale = 2) {
  const markup = svgMarkup(node);
  const img = new Image();
  img.src = `data:image/svg+xml;base64,${btoa(unescape(encodeURIComponent(markup)))}`;
  await img.decode();
  const vb = (node.getAttribute("viewBox") || "").split(/\s+/).map(Number);
  const w = vb[2] || img.width, h = vb[3] || img.height;
  const canvas = document.createElement("canvas");
  canvas.width = Math.round(w * scale);
  canvas.height = Math.round(h * scale);
  const g = canvas.getContext("2d");
  g.fillStyle = "#ffffff";
  g.fillRect(0, 0, canvas.width, canvas.height);
  g.drawImage(img, 0, 0, canvas.width, canvas.height);
  return new Promise((resolve, reject) => canvas.toBlob((b) => (b ? resolve(b) : reject(new Error("PNG encoding failed"))), "image/png"));
}

// Lines are told apart by colour and by dash pattern (never colour alone).
export const SERIES_STYLES = [["#2357c6", ""], ["#c62828", "6 3"], ["#1b7f3b", "2 2"], ["#e65100", "8 3 2 3"],
                              ["#6a1b9a", "1 3"], ["#00695c", "10 4"], ["#5b6475", "4 2 1 2"], ["#ad1457", "12 2 2 2"]];

// Several series over steps, each a line (its mean) and, where given, a shaded band.
// series: [{label, points: [[step, value, low?, high?], ...]}]. The legend is the
// figure's own text, so an exported file keeps it.
export function multiLineChart(title, series, { width = 640, height = 300, xLabel = "step" } = {}) {
  const legendRows = Math.ceil(series.length / 2);
  const m = { left: 56, right: 14, top: 26, bottom: 38 + legendRows * 15 };
  const w = width - m.left - m.right, h = height - m.top - m.bottom;
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", class: "curves-chart",
                            "aria-label": `${title}: ${series.length} series` });
  root.append(svg("text", { x: m.left, y: 16, "font-size": 13, "font-weight": 600 }, title));
  const all = series.flatMap((s) => s.points).filter((p) => Number.isFinite(p[1]));
  if (!all.length) {
    root.append(svg("text", { x: width / 2, y: height / 2, "text-anchor": "middle", "font-size": 12, fill: "#5b6475" }, "no data"));
    return root;
  }
  const ys = all.flatMap((p) => [p[1], p[2], p[3]]).filter(Number.isFinite);
  const { X, Y, group } = axes(all.map((p) => p[0]), ys, m, w, h, { ticks: 5, xLabel });
  root.append(group);
  series.forEach((s, i) => {
    const [colour, dash] = SERIES_STYLES[i % SERIES_STYLES.length];
    const pts = s.points.filter((p) => Number.isFinite(p[1]));
    const banded = pts.filter((p) => Number.isFinite(p[2]) && Number.isFinite(p[3]));
    const g = svg("g", { class: "series", "data-series": s.label, "data-points": pts.length });
    if (banded.length > 1) {
      const upper = banded.map((p) => `${X(p[0]).toFixed(1)},${Y(p[3]).toFixed(1)}`);
      const lower = banded.map((p) => `${X(p[0]).toFixed(1)},${Y(p[2]).toFixed(1)}`).reverse();
      g.append(svg("path", { class: "band", d: `M${upper.join("L")}L${lower.join("L")}Z`, fill: colour, "fill-opacity": 0.16, stroke: "none" }));
    }
    const d = pts.map((p, j) => `${j ? "L" : "M"}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join("");
    g.append(svg("path", { class: "line", d, fill: "none", stroke: colour, "stroke-width": 1.8, "stroke-dasharray": dash || null }));
    root.append(g);
    const lx = m.left + (i % 2) * (w / 2), ly = m.top + h + 44 + Math.floor(i / 2) * 15;
    root.append(svg("line", { x1: lx, x2: lx + 22, y1: ly - 4, y2: ly - 4, stroke: colour, "stroke-width": 2.2, "stroke-dasharray": dash || null }));
    let text = s.label;  // cut to its half of the legend
    while (text.length > 4 && textWidth(text, 10.5) > w / 2 - 34) text = `${text.slice(0, -2)}\u2026`;
    root.append(svg("text", { x: lx + 27, y: ly, "font-size": 10.5, class: "legend-label" }, text));
  });
  return root;
}
