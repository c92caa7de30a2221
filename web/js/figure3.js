// The paper's Figure 3 for one environment, regime and algorithm: normalised episode
// return (random policy = 0) with 95% bootstrap intervals, in three parts: unimodal
// baselines | train and test on the same multimodal latent | zero-shot cross-modal
// transfer. A bar's colour is the trained model (representation and training modality),
// as in the paper; the training modality is also told by a pattern (hatched = images)
// and every bar has a text label.
import { svg, niceTicks } from "./charts.js";

const PALETTE = [["#7a7a7a", "#3f3f3f"], ["#4caf50", "#c62828"], ["#64b5f6", "#1565c0"],
                 ["#ffb74d", "#e65100"], ["#ba68c8", "#6a1b9a"], ["#4db6ac", "#00695c"]];

export const MODALITY_LABEL = { attr: "attr", v: "v" };

// rep -> {attr: colour, v: colour}; unimodal baselines in greys, as in the paper.
export function modelColours(representations, unimodalReps = []) {
  const out = {};
  const greys = ["#9e9e9e", "#4a4a4a"];
  let i = 1;
  representations.forEach((rep) => {
    const u = unimodalReps.indexOf(rep);
    if (u >= 0) { out[rep] = { attr: greys[u % 2], v: greys[u % 2] }; return; }
    const [a, v] = PALETTE[i++ % PALETTE.length];
    out[rep] = { attr: a, v };
  });
  return out;
}

// Builds the bars: [{section, rep, train, test, row}] in plotting order. Unimodal
// baselines (attr, v) are trained and tested on their own modality.
export function figureBars(rows, representations, unimodalReps) {
  const find = (rep, train, test) => rows.find((r) => r.representation === rep &&
                                                      r.train_modality === train && r.test_modality === test);
  const bars = [];
  const add = (section, rep, train, test) => {
    const row = find(rep, train, test);
    if (row) bars.push({ section, rep, train, test, row });
  };
  for (const rep of representations) if (unimodalReps.includes(rep)) { add("unimodal", rep, "attr", "attr"); add("unimodal", rep, "v", "v"); }
  const multi = representations.filter((r) => !unimodalReps.includes(r));
  for (const rep of multi) { add("multimodal", rep, "attr", "attr"); add("multimodal", rep, "v", "v"); }
  for (const rep of multi) { add("cross-modal", rep, "attr", "v"); add("cross-modal", rep, "v", "attr"); }
  return bars;
}

// Splits a label into lines of about `width` characters, at spaces.
function wrapWords(text, width) {
  const lines = [];
  for (const word of String(text).split(" ")) {
    if (lines.length && (lines[lines.length - 1] + " " + word).length <= width) lines[lines.length - 1] += " " + word;
    else lines.push(word);
  }
  return lines;
}

export function figure3Chart(title, rows, { representations, labels = {}, unimodalReps = [] }) {
  const bars = figureBars(rows, representations, unimodalReps);
  const colours = modelColours(representations, unimodalReps);
  const barW = 18, pairGap = 3, repGap = 14, sectionGap = 30;
  const m = { left: 62, right: 12, top: 46, bottom: 84 };
  // x layout
  let x = 0, prev = null;
  const placed = [];
  for (const b of bars) {
    if (prev) x += prev.section !== b.section ? sectionGap : prev.rep !== b.rep ? repGap : pairGap;
    placed.push({ ...b, x });
    x += barW;
    prev = b;
  }
  const plotW = Math.max(x, 200), plotH = 200;
  const width = m.left + plotW + m.right, height = m.top + plotH + m.bottom;
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", class: "figure3-chart",
                            "aria-label": `${title}: ${bars.length} bars` });
  root.append(svg("defs", {}, svg("pattern", { id: "hatch", width: 5, height: 5, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" },
                                  svg("rect", { width: 2, height: 5, fill: "#ffffff", "fill-opacity": 0.75 }))));
  root.append(svg("text", { x: m.left, y: 16, "font-size": 14, "font-weight": 700 }, title));
  if (!bars.length) {
    root.append(svg("text", { x: width / 2, y: m.top + plotH / 2, "text-anchor": "middle", "font-size": 13 }, "no results yet"));
    return root;
  }
  const values = placed.flatMap((b) => [b.row.mean, b.row.ci_low ?? b.row.mean, b.row.ci_high ?? b.row.mean, 0]).filter(Number.isFinite);
  const ticks = niceTicks(Math.min(...values), Math.max(...values), 5);
  const y0 = Math.min(ticks[0], ...values), y1 = Math.max(ticks[ticks.length - 1], ...values);
  const Y = (v) => m.top + plotH - ((v - y0) / (y1 - y0 || 1)) * plotH;
  const X = (px) => m.left + px;
  for (const t of ticks) {
    root.append(svg("line", { x1: m.left, x2: m.left + plotW, y1: Y(t), y2: Y(t), stroke: "#e3e6ec" }));
    root.append(svg("text", { x: m.left - 6, y: Y(t) + 4, "text-anchor": "end", "font-size": 11 }, String(+t.toPrecision(4))));
  }
  root.append(svg("text", { transform: `translate(14 ${m.top + plotH / 2}) rotate(-90)`, "text-anchor": "middle", "font-size": 11 },
                  "return \u2212 random policy"));
  // section headers and separators
  const sections = [...new Set(placed.map((b) => b.section))];
  for (const s of sections) {
    const inS = placed.filter((b) => b.section === s);
    const a = inS[0].x, z = inS[inS.length - 1].x + barW;
    root.append(svg("text", { x: X((a + z) / 2), y: m.top - 10, "text-anchor": "middle", "font-size": 12, "font-weight": 600 }, s));
    if (s !== sections[0])
      root.append(svg("line", { x1: X(a - sectionGap / 2), x2: X(a - sectionGap / 2), y1: m.top - 24, y2: m.top + plotH + m.bottom - 4,
                                stroke: "#5b6475", "stroke-dasharray": "3 3" }));
  }
  for (const b of placed) {
    const mean = b.row.mean, lo = b.row.ci_low ?? mean, hi = b.row.ci_high ?? mean;
    const top = Y(Math.max(mean, 0)), bottom = Y(Math.min(mean, 0));
    const colour = (colours[b.rep] || { attr: "#888", v: "#444" })[b.train];
    const name = labels[b.rep] || b.rep;
    const modal = b.train === b.test ? b.train : `${b.train}\u2192${b.test}`;
    const g = svg("g", { class: "bar", "data-rep": b.rep, "data-train": b.train, "data-test": b.test, "data-section": b.section },
                  svg("title", {}, `${name}, trained on ${b.train}, tested on ${b.test}: ${mean.toFixed(1)} [${lo.toFixed(1)}, ${hi.toFixed(1)}]` +
                                   (b.row.seeds ? `, ${b.row.seeds} seeds` : "")));
    g.append(svg("rect", { x: X(b.x), y: top, width: barW, height: Math.max(bottom - top, 0.5), fill: colour, stroke: "#222", "stroke-width": 0.6 }));
    if (b.train === "v") g.append(svg("rect", { x: X(b.x), y: top, width: barW, height: Math.max(bottom - top, 0.5), fill: "url(#hatch)" }));
    const cx = X(b.x + barW / 2);
    g.append(svg("line", { x1: cx, x2: cx, y1: Y(lo), y2: Y(hi), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("line", { x1: cx - 4, x2: cx + 4, y1: Y(lo), y2: Y(lo), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("line", { x1: cx - 4, x2: cx + 4, y1: Y(hi), y2: Y(hi), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("text", { transform: `translate(${cx + 4} ${m.top + plotH + 6}) rotate(-90)`, "text-anchor": "end", "font-size": 10 }, modal));
    root.append(g);
  }
  // representation names under each pair
  const groups = new Map();
  for (const b of placed) {
    const key = `${b.section}|${b.rep}`;
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(b);
  }
  for (const [key, bs] of groups) {
    const rep = key.split("|")[1];
    const a = bs[0].x, z = bs[bs.length - 1].x + barW;
    const lines = wrapWords(labels[rep] || rep, 8);
    root.append(svg("text", { x: X((a + z) / 2), y: m.top + plotH + 60 - (lines.length - 1) * 6, "text-anchor": "middle", "font-size": 10.5, "font-weight": 600 },
                    lines.map((line, i) => svg("tspan", { x: X((a + z) / 2), dy: i ? 12 : 0 }, line))));
  }
  root.append(svg("line", { x1: m.left, x2: m.left + plotW, y1: Y(0), y2: Y(0), stroke: "#000", "stroke-width": 1.2 }));
  return root;
}

// Legend: one entry per trained model (colour + pattern + words).
export function figure3Legend(representations, labels = {}, unimodalReps = []) {
  const colours = modelColours(representations, unimodalReps);
  const root = document.createElement("div");
  root.className = "legend";
  for (const rep of representations) for (const train of ["attr", "v"]) {
    if (unimodalReps.includes(rep) && rep !== train) continue;
    const sw = svg("svg", { width: 22, height: 14, "aria-hidden": "true" },
                   svg("defs", {}, svg("pattern", { id: `lh-${rep}-${train}`, width: 5, height: 5, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" },
                                       svg("rect", { width: 2, height: 5, fill: "#fff", "fill-opacity": 0.75 }))),
                   svg("rect", { width: 22, height: 14, fill: colours[rep][train], stroke: "#222", "stroke-width": 0.6 }),
                   train === "v" ? svg("rect", { width: 22, height: 14, fill: `url(#lh-${rep}-${train})` }) : null);
    const item = document.createElement("span");
    item.append(sw, unimodalReps.includes(rep) ? `${labels[rep] || rep}${train === "v" ? ", hatched" : ", solid"}`
                                               : `${labels[rep] || rep}, trained on ${train === "v" ? "images (v, hatched)" : "attributes (attr, solid)"}`);
    root.append(item);
  }
  return root;
}
