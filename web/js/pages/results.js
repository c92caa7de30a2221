// Results of one experiment: the paper's Figure 3 (one bar chart per environment and
// regime: unimodal | multimodal | cross-modal, 95% bootstrap intervals) and the table of
// every row, with its CSV download.
import { api, clear, el, errorBanner, formatNumber } from "../util.js";
import { figure3Chart, figure3Legend } from "../figure3.js";
import { onServerEvent } from "../app.js";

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
  let results = null;

  const render = () => {
    clear(content);
    const rows = results.rows || [];
    const csv = el("a", { class: "button secondary", id: "csv-download", href: `${base}/results.csv`, download: `gwrl-${id}-results.csv` }, "Download CSV");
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
      grid.append(el("div", { class: "chart", "data-env": env, "data-regime": regime },
        figure3Chart(`${envLabels[env] || env} \u2014 ${regime === "all" ? "unimodal only" : `${regime} data regime`} (${algo.toUpperCase()})`, panel,
                     { representations: usedReps, labels, unimodalReps })));
    }
    content.append(grid);
    content.append(el("div", { class: "row" }, el("h2", {}, "Table"), el("span", { class: "spacer" }), csv));
    const cols = [["environment", "Environment"], ["regime", "Regime"], ["algorithm", "Algorithm"], ["representation", "Representation"],
                  ["setting", "Setting"], ["train_modality", "Trained on"], ["test_modality", "Tested on"]];
    const numCols = [["mean", "Return \u2212 random"], ["ci_low", "95% CI low"], ["ci_high", "95% CI high"], ["seeds", "Seeds"]];
    content.append(el("div", { class: "table-scroll" }, el("table", { class: "data compact", id: "results-table" },
      el("thead", {}, el("tr", {}, cols.map(([, h]) => el("th", {}, h)), numCols.map(([, h]) => el("th", { class: "num" }, h)))),
      el("tbody", {}, rows.map((r) => el("tr", {},
        cols.map(([k]) => el("td", {}, k === "representation" ? labels[r[k]] || r[k] : k === "environment" ? envLabels[r[k]] || r[k] : r[k])),
        numCols.map(([k]) => el("td", { class: "num" }, k === "seeds" ? r[k] ?? "\u2013" : formatNumber(r[k], 4)))))))));
  };
  const load = async () => {
    try { results = await api(`${base}/results`); render(); } catch (error) { clear(content).append(errorBanner(error)); }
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
