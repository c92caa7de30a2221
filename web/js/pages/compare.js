// Two experiments side by side: their result tables joined bar by bar with the
// difference (B - A) and whether the 95% intervals overlap, the settings in which their
// configs differ, and Figure 3 of each.
import { api, clear, el, errorBanner, formatFixed } from "../util.js";
import { figure3Chart } from "../figure3.js";
import { tableDownloads } from "../export.js";

const KEYS = ["environment", "regime", "algorithm", "representation", "train_modality", "test_modality"];
const idOf = (v) => (typeof v === "object" ? v.id : v);
const labelOf = (v) => (typeof v === "object" ? v.label || v.id : v);

// {"a.b[0]": value} for every leaf of a JSON value.
export function flatten(value, prefix = "", out = {}) {
  if (value !== null && typeof value === "object" && !(Array.isArray(value) && value.every((v) => typeof v !== "object"))) {
    for (const [k, v] of Object.entries(value)) flatten(v, Array.isArray(value) ? `${prefix}[${k}]` : prefix ? `${prefix}.${k}` : k, out);
  } else {
    out[prefix] = value;
  }
  return out;
}

export function configDiff(a, b) {
  const fa = flatten(a || {}), fb = flatten(b || {});
  const paths = [...new Set([...Object.keys(fa), ...Object.keys(fb)])].sort();
  return paths.filter((p) => JSON.stringify(fa[p]) !== JSON.stringify(fb[p]))
              .map((p) => ({ path: p, a: fa[p] === undefined ? "(absent)" : JSON.stringify(fa[p]), b: fb[p] === undefined ? "(absent)" : JSON.stringify(fb[p]) }));
}

export function joinResults(rowsA, rowsB) {
  const key = (r) => KEYS.map((k) => r[k]).join("|");
  const byKey = new Map();
  for (const r of rowsA) byKey.set(key(r), { ...Object.fromEntries(KEYS.map((k) => [k, r[k]])), setting: r.setting, a: r });
  for (const r of rowsB) {
    const k = key(r);
    if (!byKey.has(k)) byKey.set(k, { ...Object.fromEntries(KEYS.map((kk) => [kk, r[kk]])), setting: r.setting });
    byKey.get(k).b = r;
  }
  return [...byKey.values()].map((j) => ({
    ...j,
    a_mean: j.a ? j.a.mean : null, a_ci_low: j.a ? j.a.ci_low : null, a_ci_high: j.a ? j.a.ci_high : null,
    b_mean: j.b ? j.b.mean : null, b_ci_low: j.b ? j.b.ci_low : null, b_ci_high: j.b ? j.b.ci_high : null,
    difference: j.a && j.b ? j.b.mean - j.a.mean : null,
    intervals_overlap: j.a && j.b ? !(j.a.ci_high < j.b.ci_low || j.b.ci_high < j.a.ci_low) : null,
  }));
}

export async function compareView(idA, idB) {
  const [options, list] = await Promise.all([api("/api/options"), api("/api/experiments")]);
  const experiments = list.experiments.sort((a, b) => (b.created_at || 0) - (a.created_at || 0));
  idA ||= experiments[1] ? experiments[1].id : experiments[0] && experiments[0].id;
  idB ||= experiments[0] ? experiments[0].id : null;
  const picker = (id, value) => el("select", { id, "aria-label": id }, experiments.map((e) =>
    el("option", { value: e.id, selected: e.id === value || null }, `${e.name || e.id} (#${e.id}, ${e.status})`)));
  const pa = picker("compare-a", idA), pb = picker("compare-b", idB);
  const go = () => { location.hash = `#/compare/${encodeURIComponent(pa.value)}/${encodeURIComponent(pb.value)}`; };
  pa.addEventListener("change", go);
  pb.addEventListener("change", go);
  const content = el("div");
  const node = el("section", {}, el("div", { class: "row" }, el("h1", {}, "Compare experiments"), el("span", { class: "spacer" }),
                                    el("label", {}, "A ", pa), el("label", {}, "B ", pb)), content);
  if (!idA || !idB) { content.append(el("p", { class: "muted" }, "Two experiments are needed.")); return { node }; }
  let a, b, ra, rb;
  try {
    const base = (id) => `/api/experiments/${encodeURIComponent(id)}`;
    [a, b, ra, rb] = await Promise.all([api(base(idA)), api(base(idB)), api(`${base(idA)}/results`), api(`${base(idB)}/results`)]);
  } catch (error) { content.append(errorBanner(error)); return { node }; }
  const labels = Object.fromEntries(options.representations.map((r) => [idOf(r), labelOf(r)]));
  const reps = options.representations.map(idOf);
  const unimodalReps = options.unimodal_representations || [];
  const name = (e) => `${e.name || e.id} (#${e.id})`;

  const joined = joinResults(ra.rows || [], rb.rows || []);
  const cell = (v) => el("td", { class: "num" }, formatFixed(v, 1));
  const ci = (r) => (r ? `[${formatFixed(r.ci_low, 1)}, ${formatFixed(r.ci_high, 1)}]` : "\u2013");
  const columns = [...KEYS, "setting", "a_mean", "a_ci_low", "a_ci_high", "b_mean", "b_ci_low", "b_ci_high", "difference", "intervals_overlap"];
  content.append(el("div", { class: "row" }, el("h2", {}, `Results: A = ${name(a)}, B = ${name(b)}`), el("span", { class: "spacer" }),
                    tableDownloads(() => joined.map((j) => Object.fromEntries(columns.map((c) => [c, j[c]]))), columns, `gwrl-compare-${idA}-${idB}`, "compare")));
  content.append(el("div", { class: "table-scroll" }, el("table", { class: "data compact", id: "compare-table" },
    el("thead", {}, el("tr", {}, ["Environment", "Regime", "Algorithm", "Representation", "Trained on", "Tested on"].map((h) => el("th", {}, h)),
                       el("th", { class: "num" }, "A"), el("th", {}, "A 95% CI"), el("th", { class: "num" }, "B"), el("th", {}, "B 95% CI"),
                       el("th", { class: "num" }, "B \u2212 A"), el("th", {}, "intervals"))),
    el("tbody", {}, joined.map((j) => el("tr", { "data-setting": j.setting },
      KEYS.map((k) => el("td", {}, k === "representation" ? labels[j[k]] || j[k] : j[k])),
      cell(j.a_mean), el("td", {}, ci(j.a)), cell(j.b_mean), el("td", {}, ci(j.b)),
      el("td", { class: `num ${j.difference > 0 ? "diff-pos" : j.difference < 0 ? "diff-neg" : ""}`, "data-difference": j.difference ?? "" },
         j.difference === null ? "\u2013" : `${j.difference > 0 ? "+" : ""}${formatFixed(j.difference, 1)}`),
      el("td", {}, j.intervals_overlap === null ? "only in one" : j.intervals_overlap ? "overlap" : "disjoint")))))));

  const diff = configDiff(a.config, b.config);
  content.append(el("h2", {}, "Config differences"));
  content.append(diff.length
    ? el("table", { class: "data compact", id: "config-diff" }, el("thead", {}, el("tr", {}, el("th", {}, "setting"), el("th", {}, "A"), el("th", {}, "B"))),
         el("tbody", {}, diff.map((d) => el("tr", { "data-path": d.path }, el("td", {}, d.path), el("td", {}, d.a), el("td", {}, d.b)))))
    : el("p", { class: "muted", id: "config-diff" }, "The two configs are the same."));

  content.append(el("h2", {}, "Figure 3"));
  const figures = el("div", { class: "compare", id: "compare-figures" });
  for (const [e, r] of [[a, ra], [b, rb]]) {
    const col = el("div", { "data-experiment": e.id }, el("h3", {}, name(e)));
    const rows = r.rows || [];
    const panels = [...new Set(rows.map((x) => `${x.environment}|${x.algorithm}|${x.regime}`))].filter((k) => !k.endsWith("|all"));
    if (!panels.length && rows.length) panels.push(...new Set(rows.map((x) => `${x.environment}|${x.algorithm}|all`)));
    for (const p of panels) {
      const [env, algo, regime] = p.split("|");
      const mine = rows.filter((x) => x.environment === env && x.algorithm === algo && (x.regime === regime || x.regime === "all"));
      const used = reps.filter((x) => mine.some((m) => m.representation === x));
      col.append(el("div", { class: "chart scaled" }, figure3Chart(`${env} \u2014 ${regime} (${algo.toUpperCase()})`, mine, { representations: used, labels, unimodalReps })));
    }
    if (!rows.length) col.append(el("p", { class: "muted" }, "No results yet."));
    figures.append(col);
  }
  content.append(figures);
  return { node };
}
