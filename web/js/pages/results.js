// Results of one experiment: the paper's Figure 3 (one bar chart per environment and
// regime: unimodal | multimodal | cross-modal, 95% bootstrap intervals), the failing-sensor
// figure per environment when the experiment has a robustness block (the server draws it:
// the same SVG as `gwrl figures`), and the table of every row, with its CSV download.
import { api, clear, el, errorBanner, formatFixed } from "../util.js";
import { figure3Chart, figure3Legend } from "../figure3.js";
import { onServerEvent } from "../app.js";
import { chartDownloads } from "../export.js";

// Returns are sums of rewards over an episode: one decimal, the same in every row.
const RETURN_DECIMALS = 1;
const idOf = (v) => (typeof v === "object" ? v.id : v);
const labelOf = (v) => (typeof v === "object" ? v.label || v.id : v);

export async function resultsView(id) {
  const [options, list] = await Promise.all([api("/api/options"), api("/api/experiments")]);
  const experiments = list.experiments.sort((a, b) => (b.created_at || 0) - (a.created_at || 0));
  if (!id && experiments.length) id = (experiments.find((e) => e.status === "done") || experiments[0]).id;
  const picker = el("select", { id: "results-experiment", "aria-label": "experiment" },
    experiments.map((e) => el("option", { value: e.id, selected: e.id === id || null }, `${e.name || e.id} (${e.status})`)));
  picker.addEventListener("change", () => { location.hash = `#/results/${encodeURIComponent(picker.value)}`; });
  const algoPicker = el("select", { id: "results-algorithm", "aria-label": "algorithm" });
  const content = el("div");
  const node = el("section", {},
    el("div", { class: "row" }, el("h1", {}, "Results"), el("span", { class: "spacer" }),
       el("label", {}, "experiment ", picker), el("label", {}, "algorithm ", algoPicker)),
    content);
  if (!id) { content.append(el("p", { class: "muted" }, "No experiments yet.")); return { node }; }

  const reps = options.representations.map(idOf);
  const labels = Object.fromEntries(options.representations.map((r) => [idOf(r), labelOf(r)]));
  const envLabels = Object.fromEntries((options.environments || []).map((r) => [idOf(r), labelOf(r)]));
  const unimodalReps = options.unimodal_representations || [];
  const base = `/api/experiments/${encodeURIComponent(id)}`;
  let results = null, seedRows = [];

  const render = () => {
    clear(content);
    const rows = results.rows || [];
    const link = (idAttr, href, file, text) => el("a", { class: "button secondary small", id: idAttr, href, download: file }, text);
    const csv = el("span", { class: "downloads" }, "bars: ",
      link("csv-download", `${base}/results.csv`, `gwrl-${id}-results.csv`, "CSV"),
      link("json-download", `${base}/results`, `gwrl-${id}-results.json`, "JSON"), " per seed: ",
      link("seeds-csv-download", `${base}/results/seeds.csv`, `gwrl-${id}-seeds.csv`, "CSV"),
      link("seeds-json-download", `${base}/results/seeds`, `gwrl-${id}-seeds.json`, "JSON"), " ",
      el("a", { class: "button secondary small", id: "compare-link", href: `#/compare/${encodeURIComponent(id)}/${encodeURIComponent((experiments.find((e) => e.id !== id) || { id }).id)}` }, "Compare\u2026"));
    if (!rows.length) {
      content.append(el("div", { class: "banner info" }, results.complete === false ? "No results yet: they appear as the evaluation stages finish."
                                                                                  : "This experiment has no results."), csv);
      return;
    }
    const algos = [...new Set(rows.map((r) => r.algorithm))];
    if (!algos.includes(algoPicker.value)) {
      clear(algoPicker).append(...algos.map((a) => el("option", { value: a }, a)));
      algoPicker.value = algos[0];
    }
    const algo = algoPicker.value;
    const mine = rows.filter((r) => r.algorithm === algo);
    const usedReps = reps.filter((r) => mine.some((x) => x.representation === r));
    const envs = [...new Set(mine.map((r) => r.environment))];
    // Unimodal policies do not depend on the regime ("all"): they appear in every panel.
    const regimes = [...new Set(mine.map((r) => r.regime).filter((r) => r !== "all"))];
    if (!regimes.length) regimes.push("all");
    content.append(el("p", { class: "muted" }, "Mean episode return minus that of a uniformly random policy (0 = chance), ",
                      "over policy seeds, with 95% bootstrap confidence intervals.",
                      results.complete === false ? " Partial: some stages have not finished." : ""));
    content.append(figure3Legend(usedReps, labels, unimodalReps));
    const grid = el("div", { class: "figure3", id: "figure3" });
    for (const env of envs) for (const regime of regimes) {
      const panel = mine.filter((r) => r.environment === env && (r.regime === regime || r.regime === "all"));
      if (!panel.length) continue;
      const box = el("div", { class: "chart", "data-env": env, "data-regime": regime });
      box.append(el("div", { class: "chart-tools" }, chartDownloads(() => box.querySelector("svg"), `gwrl-${id}-figure3-${env}-${regime}-${algo}`)));
      grid.append(box);
      box.append(
        figure3Chart(`${envLabels[env] || env} \u2014 ${regime === "all" ? "unimodal only" : `${regime} data regime`} (${algo.toUpperCase()})`, panel,
                     { representations: usedReps, labels, unimodalReps }));
    }
    content.append(grid);
    const robustFigures = (results.robustness_figures || []).filter((f) => f.algorithm === algo && f.svg);
    if (robustFigures.length) {
      content.append(el("h2", {}, "Failing sensors"),
        el("p", { class: "muted" }, "Normalised return against the flicker probability p, the noise scale s and the switch step k, ",
           "one line per representation with its 95% bootstrap band; the table below lists every point."));
      for (const f of robustFigures)
        content.append(el("div", { class: "chart robustness", "data-env": f.environment },
          el("img", { alt: `failing sensors, ${envLabels[f.environment] || f.environment}`, src: `data:image/svg+xml;charset=utf-8,${encodeURIComponent(f.svg)}` })));
    }
    content.append(el("div", { class: "row" }, el("h2", {}, "Table"), el("span", { class: "spacer" }), csv));
    const cols = [["environment", "Environment"], ["regime", "Regime"], ["algorithm", "Algorithm"], ["representation", "Representation"],
                  ["setting", "Setting"], ["train_modality", "Trained on"], ["test_modality", "Tested on"]];
    const numCols = [["mean", "Return \u2212 random"], ["ci_low", "95% CI low"], ["ci_high", "95% CI high"], ["seeds", "Seeds"]];
    content.append(el("div", { class: "table-scroll" }, el("table", { class: "data compact", id: "results-table" },
      el("thead", {}, el("tr", {}, cols.map(([, h]) => el("th", {}, h)), numCols.map(([, h]) => el("th", { class: "num" }, h)))),
      el("tbody", {}, rows.concat((results.robustness || []).filter((r) => r.algorithm === algo).map((r) => ({ ...r, setting: r.label || r.setting }))).map((r) => el("tr", {},
        cols.map(([k]) => el("td", {}, k === "representation" ? labels[r[k]] || r[k] : k === "environment" ? envLabels[r[k]] || r[k] : r[k])),
        numCols.map(([k]) => el("td", { class: "num" }, k === "seeds" ? r[k] ?? "\u2013" : formatFixed(r[k], RETURN_DECIMALS)))))))));
    // The rows behind every bar: one per policy seed and test modality.
    // A failing-sensor row's setting carries its level (switch 25, flicker 0.25).
    const seedCols = ["environment", "regime", "algorithm", "representation", "train_modality", "test_modality", "setting", "seed"];
    const seedCell = (r, c) => (c === "setting" && r.level != null ? `${r.setting} ${r.level}` : r[c]);
    content.append(el("details", { id: "seed-rows" }, el("summary", {}, `Per-seed rows (${seedRows.length})`),
      el("div", { class: "table-scroll" }, el("table", { class: "data compact", id: "seed-table" },
        el("thead", {}, el("tr", {}, seedCols.map((c) => el("th", {}, c.replace("_", " "))),
                           ["return \u2212 random", "return", "random"].map((h) => el("th", { class: "num" }, h)))),
        el("tbody", {}, seedRows.map((r) => el("tr", {}, seedCols.map((c) => el("td", {}, seedCell(r, c))),
          ["normalised_return", "mean_return", "random_return"].map((c) => el("td", { class: "num" }, formatFixed(r[c], RETURN_DECIMALS))))))))));
  };
  const load = async () => {
    try {
      [results, seedRows] = await Promise.all([api(`${base}/results`), api(`${base}/results/seeds`).then((r) => r.rows)]);
      render();
    } catch (error) { clear(content).append(errorBanner(error)); }
  };
  algoPicker.addEventListener("change", render);
  await load();
  let pending = null;
  const stop = onServerEvent((type, data) => {
    if ((data.experiment || data.id) === id && (type === "results" || type === "experiment" || type === "stage"))
      pending ||= setTimeout(() => { pending = null; load(); }, 1000);
  });
  return { node, teardown: () => { stop(); clearTimeout(pending); } };
}
