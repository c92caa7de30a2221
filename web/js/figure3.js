// The paper's Figure 3 for one environment, regime and algorithm: normalised episode
// return (random policy = 0) with 95% bootstrap intervals, in three parts: unimodal
// baselines | train and test on the same multimodal latent | zero-shot cross-modal
// transfer. A bar's colour is the trained model (representation and training modality),
// as in the paper; the training modality is also told by a pattern (hatched = images)
// and every bar has a text label.
import { svg, niceTicks, textWidth } from "./charts.js";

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

// Every label gets the room it needs: a representation's group is at least as wide as its
// name, a section at least as wide as its heading, the bottom margin as tall as the
// longest rotated bar label, so no two labels overlap at any scale (the SVG scales as one).
export function figure3Chart(title, rows, { representations, labels = {}, unimodalReps = [] }) {
  const bars = figureBars(rows, representations, unimodalReps);
  const colours = modelColours(representations, unimodalReps);
  const barW = 18, pairGap = 3, groupGap = 10, sectionGap = 30, pad = 6;
  const repFont = 10.5, repLine = 12, modalFont = 10, headFont = 12;
  const modalOf = (b) => (b.train === b.test ? b.train : `${b.train}\u2192${b.test}`);
  // Groups (one representation within a section) and sections, with their label widths.
  const sections = [];
  for (const b of bars) {
    let s = sections[sections.length - 1];
    if (!s || s.name !== b.section) sections.push((s = { name: b.section, groups: [] }));
    let g = s.groups[s.groups.length - 1];
    if (!g || g.rep !== b.rep) s.groups.push((g = { rep: b.rep, bars: [] }));
    g.bars.push(b);
  }
  for (const s of sections) {
    for (const g of s.groups) {
      g.lines = wrapWords(labels[g.rep] || g.rep, 10);
      const barsW = g.bars.length * barW + (g.bars.length - 1) * pairGap;
      g.w = Math.max(barsW, ...g.lines.map((l) => textWidth(l, repFont, 600) + pad));
      g.barsW = barsW;
    }
    const groupsW = s.groups.reduce((a, g) => a + g.w, 0) + (s.groups.length - 1) * groupGap;
    s.w = Math.max(groupsW, textWidth(s.name, headFont, 600) + 2 * pad);
    s.groupsW = groupsW;
  }
  // x layout: sections left to right, groups centred in their section, bars in their group.
  const placed = [];
  let x = 0;
  for (const s of sections) {
    s.x = x;
    let gx = x + (s.w - s.groupsW) / 2;
    for (const g of s.groups) {
      g.x = gx;
      let bx = gx + (g.w - g.barsW) / 2;
      for (const b of g.bars) { placed.push({ ...b, x: bx }); bx += barW + pairGap; }
      gx += g.w + groupGap;
    }
    x += s.w + sectionGap;
  }
  const plotW = Math.max(x - sectionGap, 200), plotH = 200;
  const modalH = Math.max(0, ...placed.map((b) => textWidth(modalOf(b), modalFont)));
  const maxLines = Math.max(1, ...sections.flatMap((s) => s.groups.map((g) => g.lines.length)));
  const m = { left: 62, right: 12, top: 46, bottom: 6 + modalH + 8 + maxLines * repLine + 6 };
  const width = Math.max(m.left + plotW + m.right, textWidth(title, 14, 700) + m.left + 12);
  const height = m.top + plotH + m.bottom;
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
    root.append(svg("text", { x: m.left - 6, y: Y(t) + 4, "text-anchor": "end", "font-size": 11, class: "tick" }, String(+t.toPrecision(4))));
  }
  root.append(svg("text", { transform: `translate(14 ${m.top + plotH / 2}) rotate(-90)`, "text-anchor": "middle", "font-size": 11 },
                  "return \u2212 random policy"));
  sections.forEach((s, i) => {
    root.append(svg("text", { x: X(s.x + s.w / 2), y: m.top - 10, "text-anchor": "middle", "font-size": headFont, "font-weight": 600, class: "section" }, s.name));
    if (i)
      root.append(svg("line", { x1: X(s.x - sectionGap / 2), x2: X(s.x - sectionGap / 2), y1: m.top - 24, y2: height - 4,
                                stroke: "#5b6475", "stroke-dasharray": "3 3" }));
  });
  for (const b of placed) {
    const mean = b.row.mean, lo = b.row.ci_low ?? mean, hi = b.row.ci_high ?? mean;
    const top = Y(Math.max(mean, 0)), bottom = Y(Math.min(mean, 0));
    const colour = (colours[b.rep] || { attr: "#888", v: "#444" })[b.train];
    const name = labels[b.rep] || b.rep;
    const g = svg("g", { class: "bar", "data-rep": b.rep, "data-train": b.train, "data-test": b.test, "data-section": b.section },
                  svg("title", {}, `${name}, trained on ${b.train}, tested on ${b.test}: ${mean.toFixed(1)} [${lo.toFixed(1)}, ${hi.toFixed(1)}]` +
                                   (b.row.seeds ? `, ${b.row.seeds} seeds` : "")));
    g.append(svg("rect", { x: X(b.x), y: top, width: barW, height: Math.max(bottom - top, 0.5), fill: colour, stroke: "#222", "stroke-width": 0.6 }));
    if (b.train === "v") g.append(svg("rect", { x: X(b.x), y: top, width: barW, height: Math.max(bottom - top, 0.5), fill: "url(#hatch)" }));
    const cx = X(b.x + barW / 2);
    g.append(svg("line", { x1: cx, x2: cx, y1: Y(lo), y2: Y(hi), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("line", { x1: cx - 4, x2: cx + 4, y1: Y(lo), y2: Y(lo), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("line", { x1: cx - 4, x2: cx + 4, y1: Y(hi), y2: Y(hi), stroke: "#000", "stroke-width": 1.2 }));
    g.append(svg("text", { transform: `translate(${cx + 3.5} ${m.top + plotH + 6}) rotate(-90)`, "text-anchor": "end", "font-size": modalFont, class: "modal" },
                 modalOf(b)));
    root.append(g);
  }
  // Representation names under their bars, below the longest rotated label.
  const nameTop = m.top + plotH + 6 + modalH + 8;
  for (const s of sections) for (const g of s.groups) {
    const cx = X(g.x + g.w / 2);
    root.append(svg("text", { x: cx, y: nameTop + repFont, "text-anchor": "middle", "font-size": repFont, "font-weight": 600, class: "rep" },
                    g.lines.map((line, i) => svg("tspan", { x: cx, dy: i ? repLine : 0 }, line))));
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
