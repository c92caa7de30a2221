// Training curves across stages and experiments: the policy stages of one setting (same
// experiment, same stage key but the seed) grouped, their mean drawn with a band over
// seeds (one standard deviation, or min to max), smoothed by a trailing window measured
// in steps (so it does not depend on how densely a series was logged); or every chosen
// stage on its own. Any stages of any experiments can be overlaid.
import { api, clear, el, errorBanner } from "../util.js";
import { multiLineChart } from "../charts.js";
import { chartDownloads, tableDownloads } from "../export.js";

// "policy/simple-shapes/gw/full/attr/ppo/s1" -> "policy/simple-shapes/gw/full/attr/ppo"
export const settingOf = (key) => String(key).replace(/\/s\d+$/, "");

// Trailing mean over (step - window, step]; window 0 leaves the series as it is.
export function smooth(points, window) {
  if (!(window > 0)) return points;
  const out = [];
  let lo = 0, sum = 0;
  for (let i = 0; i < points.length; ++i) {
    sum += points[i][1];
    while (points[lo][0] <= points[i][0] - window) sum -= points[lo++][1];
    out.push([points[i][0], sum / (i - lo + 1)]);
  }
  return out;
}

// Linear interpolation of a sorted series at x (none outside its range).
function at(points, x) {
  if (!points.length || x < points[0][0] || x > points[points.length - 1][0]) return undefined;
  let a = 0, b = points.length - 1;
  while (b - a > 1) { const mid = (a + b) >> 1; if (points[mid][0] <= x) a = mid; else b = mid; }
  const [xa, ya] = points[a], [xb, yb] = points[b];
  return xb === xa ? ya : ya + ((yb - ya) * (x - xa)) / (xb - xa);
}

// Mean and band of several series on the union of their steps, where at least one covers.
export function aggregate(seriesList, band) {
  const steps = [...new Set(seriesList.flatMap((s) => s.map((p) => p[0])))].sort((a, b) => a - b);
  const out = [];
  for (const x of steps) {
    const v = seriesList.map((s) => at(s, x)).filter(Number.isFinite);
    if (!v.length) continue;
    const mean = v.reduce((a, b) => a + b, 0) / v.length;
    if (v.length < 2 || band === "none") { out.push([x, mean]); continue; }
    if (band === "minmax") { out.push([x, mean, Math.min(...v), Math.max(...v)]); continue; }
    const sd = Math.sqrt(v.reduce((a, b) => a + (b - mean) ** 2, 0) / (v.length - 1));
    out.push([x, mean, mean - sd, mean + sd]);
  }
  return out;
}

export async function curvesView() {
  const experiments = (await api("/api/experiments")).experiments.sort((a, b) => (b.created_at || 0) - (a.created_at || 0));
  const params = new URLSearchParams(location.hash.split("?")[1] || "");
  const wanted = new Set((params.get("experiments") || (experiments[0] ? experiments[0].id : "")).split(",").filter(Boolean));
  const boxes = experiments.map((e) => el("label", {}, el("input", { type: "checkbox", name: "curves-experiment", value: e.id, checked: wanted.has(e.id) || null }),
                                         ` ${e.name || e.id} (#${e.id})`));
  const kind = el("select", { id: "curves-kind", "aria-label": "stage kind" }, ["policy", "vae", "gw", "avae", "all"].map((k) => el("option", { value: k }, k)));
  const filter = el("input", { type: "text", id: "curves-filter", placeholder: "stage key contains\u2026", "aria-label": "stage filter" });
  const metric = el("select", { id: "curves-metric", "aria-label": "metric" });
  const group = el("select", { id: "curves-group", "aria-label": "grouping" },
    el("option", { value: "setting" }, "seeds of a setting together"), el("option", { value: "stage" }, "every stage alone"));
  const band = el("select", { id: "curves-band", "aria-label": "band" },
    el("option", { value: "sd" }, "\u00B11 standard deviation"), el("option", { value: "minmax" }, "min to max"), el("option", { value: "none" }, "none"));
  const windowInput = el("input", { type: "number", id: "curves-window", min: 0, step: 1, value: 0, "aria-label": "smoothing window in steps" });
  const message = el("div");
  const chartBox = el("div", { class: "chart", id: "curves-chart" });
  const summary = el("p", { class: "muted", id: "curves-summary" });
  const node = el("section", {}, el("h1", {}, "Curves"),
    el("div", { class: "panel" }, el("div", { class: "choices", id: "curves-experiments" }, boxes),
       el("div", { class: "controls" }, el("label", {}, "stages", kind), el("label", {}, "filter", filter), el("label", {}, "metric", metric),
          el("label", {}, "group", group), el("label", {}, "band over seeds", band), el("label", {}, "smoothing window (steps)", windowInput))),
    message, summary, chartBox);

  const cache = new Map();  // experiment id -> {experiment, stages, metrics}
  const load = async (id) => {
    if (!cache.has(id)) {
      const b = `/api/experiments/${encodeURIComponent(id)}`;
      const [experiment, stages, metrics] = await Promise.all([api(b), api(`${b}/stages`), api(`${b}/metrics`)]);
      cache.set(id, { experiment, stages: stages.stages, metrics: metrics.metrics });
    }
    return cache.get(id);
  };
  let lastSeries = [];
  const render = async () => {
    const ids = boxes.map((b) => b.querySelector("input")).filter((i) => i.checked).map((i) => i.value);
    let loaded;
    try { loaded = await Promise.all(ids.map(load)); clear(message); } catch (error) { clear(message).append(errorBanner(error)); return; }
    const chosen = [];
    for (const d of loaded) for (const s of d.stages) {
      if (kind.value !== "all" && s.kind !== kind.value) continue;
      if (filter.value && !s.key.includes(filter.value)) continue;
      chosen.push({ exp: d.experiment, stage: s, metrics: d.metrics[s.id] || {} });
    }
    const names = [...new Set(chosen.flatMap((c) => Object.keys(c.metrics)))].sort();
    const keep = metric.value;
    clear(metric).append(...names.map((n) => el("option", { value: n }, n)));
    metric.value = names.includes(keep) ? keep : names.find((n) => /ep_rew_mean|return/.test(n)) || names[0] || "";
    const groups = new Map();
    for (const c of chosen) {
      const points = c.metrics[metric.value];
      if (!points || !points.length) continue;
      const key = `${c.exp.id}|${group.value === "setting" ? settingOf(c.stage.key) : c.stage.key}`;
      if (!groups.has(key)) groups.set(key, { exp: c.exp, name: group.value === "setting" ? settingOf(c.stage.key) : c.stage.key, runs: [] });
      groups.get(key).runs.push(smooth(points, Number(windowInput.value) || 0));
    }
    const many = ids.length > 1;
    lastSeries = [...groups.values()].map((g) => ({
      label: `${many ? `#${g.exp.id} ` : ""}${g.name}${g.runs.length > 1 ? ` (${g.runs.length} seeds)` : ""}`,
      seeds: g.runs.length,
      points: aggregate(g.runs, band.value),
    }));
    summary.textContent = `${lastSeries.length} curves from ${chosen.length} stages of ${ids.length} experiment${ids.length === 1 ? "" : "s"}` +
      (Number(windowInput.value) > 0 ? `, smoothed over ${windowInput.value} steps` : "");
    const chart = multiLineChart(metric.value || "no metric", lastSeries, { width: 900, height: 300 + Math.ceil(lastSeries.length / 2) * 15 });
    clear(chartBox).append(el("div", { class: "chart-tools" },
      chartDownloads(() => chartBox.querySelector("svg"), `gwrl-curves-${(metric.value || "metric").replace(/[^\w.-]+/g, "_")}`, "curves"),
      tableDownloads(() => lastSeries.flatMap((s) => s.points.map((p) => ({ series: s.label, seeds: s.seeds, step: p[0], mean: p[1], low: p[2], high: p[3] }))),
                     ["series", "seeds", "step", "mean", "low", "high"], "gwrl-curves", "curves-data")), chart);
  };
  for (const input of [kind, metric, group, band]) input.addEventListener("change", render);
  windowInput.addEventListener("change", render);
  filter.addEventListener("change", render);
  for (const b of boxes) b.querySelector("input").addEventListener("change", render);
  await render();
  return { node };
}
