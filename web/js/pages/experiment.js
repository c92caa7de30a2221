// One experiment: status and progress, the stage graph (live), the training curves and
// held-out evaluation of the selected stage (for a VAE, the linear probe of its latent
// beside a constant prediction), and the pictures the stages saved: VAE latent traversals
// and reconstructions, GW translations (image imagined from attributes beside the real one).
import { api, clear, decimalsFor, el, elapsed, errorBanner, formatDuration, formatFixed, formatTime, formatTimeLeft, isActive, progressBar, statusBadge } from "../util.js";
import { lineChart, stageGraph } from "../charts.js";
import { chartDownloads } from "../export.js";
import { onServerEvent } from "../app.js";

const TRAINING_KINDS = new Set(["vae", "gw", "avae", "policy"]);
const EVALUATED_KINDS = new Set(["vae", "gw", "avae"]);  // stages whose eval.json is flat metrics
const UNITS = { m: "m", deg: "deg", px: "px", 255: "/255" };

const formatValue = (v) => (typeof v !== "number" ? String(v) : Number.isInteger(v) ? String(v) : v.toPrecision(3));

// "table_pos_m" -> ["table position", "m"]
function metricLabel(name) {
  const parts = name.split("_");
  const unit = UNITS[parts[parts.length - 1]];
  const words = (unit ? parts.slice(0, -1) : parts).join(" ").replace(/\bpos\b/, "position");
  return [words, unit || ""];
}

// The probe rows (probe/<m> beside probe_constant/<m>), then every other number.
function evaluationView(data) {
  const probe = Object.keys(data).filter((k) => k.startsWith("probe/")).map((k) => k.slice(6));
  const others = Object.keys(data).filter((k) => !k.startsWith("probe") && typeof data[k] === "number");
  const out = [];
  if (probe.length) {
    // The probe, its constant baseline and the reference code, each metric a row. One
    // precision for the whole table, so that each column reads with one: the finest any row
    // needs for 3 significant digits of its largest value (an accuracy's 2 decimals rather
    // than the degrees' 0), so no row loses digits.
    const values = probe.map((m) => [data[`probe/${m}`], data[`probe_constant/${m}`], data[`probe_reference/${m}`]]);
    const digits = Math.max(0, ...values.map((v) => decimalsFor(v, 3)));
    const rows = probe.map((m, i) => {
      const [label, unit] = metricLabel(m);
      return el("tr", { "data-metric": m }, el("td", {}, label),
                values[i].map((v) => el("td", { class: "num" }, formatFixed(v, digits))), el("td", {}, unit));
    });
    out.push(el("h3", {}, "Linear probe of the latent"),
             el("p", { class: "muted" }, `Ridge regression from the posterior mean, fitted on ${formatValue(data["probe_items/train"])} training items, ` +
                `scored on ${formatValue(data["probe_items/test"])} held-out items with the object in view; "constant" predicts the training mean; ` +
                `"ideal code" is the same probe of the scene's factors as the camera shows them, the best any view-based latent can do linearly.`),
             el("table", { class: "data compact", id: "probe-table", style: "width: auto" },
                el("thead", {}, el("tr", {}, el("th", {}, "attribute"), el("th", { class: "num" }, "probe"),
                                   el("th", { class: "num" }, "constant"),
                                   el("th", { class: "num" }, "ideal code"), el("th", {}, "unit"))),
                el("tbody", {}, rows)));
  }
  if (others.length)
    out.push(el("h3", {}, "Held-out metrics"),
             el("dl", { class: "kv", id: "eval-metrics" }, others.flatMap((k) => [el("dt", {}, k), el("dd", {}, formatValue(data[k]))])));
  return out.length ? out : [el("p", { class: "muted" }, "The evaluation holds no numbers.")];
}
const KIND_TITLE = { traversal: "VAE latent traversals", reconstruction: "VAE reconstructions",
                     translation: "GW translations", episode: "Episodes", other: "Other pictures" };

export async function experimentView(id) {
  const base = `/api/experiments/${encodeURIComponent(id)}`;
  const header = el("div", { class: "panel", id: "experiment-header" });
  const graph = el("div", { class: "stage-graph panel", id: "stage-graph" });
  const curvesTitle = el("h2", {}, "Training curves");
  const stagePicker = el("select", { id: "stage-picker", "aria-label": "stage" });
  const curves = el("div", { class: "charts", id: "curves" });
  const evaluation = el("div", { class: "panel", id: "evaluation" });
  const gallery = el("div", { id: "artifacts" });
  const message = el("div");
  const exports = el("span", { class: "downloads" });
  const node = el("section", {}, message, header, el("h2", {}, "Stages"), graph,
                  el("div", { class: "row" }, curvesTitle, el("span", { class: "spacer" }),
                     el("label", {}, "stage ", stagePicker)), el("div", { class: "row" }, exports), curves,
                  el("h2", {}, "Held-out evaluation"), evaluation,
                  el("h2", {}, "Pictures"), gallery);
  let experiment = null, stages = [], selected = null, userPicked = false, artifactNames = "";
  let fetchedAt = Date.now();  // when experiment and stages (and their time left) were read

  const renderHeader = () => {
    const e = experiment;
    const cancel = el("button", { class: "secondary", id: "cancel", disabled: !isActive(e.status) || null,
      onclick: async () => { try { await api(`${base}/cancel`, { method: "POST" }); refresh(); } catch (err) { clear(message).append(errorBanner(err)); } } }, "Cancel");
    const remove = el("button", { class: "danger", id: "delete",
      onclick: async () => {
        if (!confirm(`Delete experiment ${e.name || e.id} and its files?`)) return;
        try { await api(base, { method: "DELETE" }); location.hash = "#/experiments"; } catch (err) { clear(message).append(errorBanner(err)); }
      } }, "Delete");
    clear(header).append(
      el("div", { class: "row" }, el("h1", {}, e.name || e.id), statusBadge(e.status), el("span", { class: "spacer" }),
         el("a", { class: "button secondary", href: `#/results/${encodeURIComponent(e.id)}` }, "Results"), cancel, remove),
      el("div", { class: "row" },
         el("div", { style: "flex: 1; min-width: 260px", id: "experiment-progress" }, progressBar(e.progress, e.status)),
         el("dl", { class: "kv" }, el("dt", {}, "preset"), el("dd", {}, e.preset || "\u2013"),
            el("dt", {}, "started"), el("dd", {}, formatTime(e.started_at)),
            el("dt", {}, "duration"), el("dd", { "data-duration": "" }, formatDuration(elapsed(e))),
            el("dt", {}, "time left"), el("dd", { id: "time-left", "data-time-left": "" }, timeLeftText()))),
      el("ul", { class: "running-stages", id: "running-stages" },
         stages.filter((s) => s.status === "running").map((s) => el("li", { "data-stage": s.id },
           `${s.label || s.id}: ${Math.round((s.progress || 0) * 100)}%, `,
           s.job ? el("span", { class: "stage-job", "data-stage-job": s.id }, s.job) : null, s.job ? ", " : null,
           "time left ", el("span", { "data-stage-left": s.id }, stageLeftText(s))))),
      ...(e.error ? [el("div", { class: "banner error" }, e.error)] : []));
  };
  // Estimates from the server (progress rates, measured stage times), counted down here
  // between updates.
  const timeLeftText = () => {
    if (!experiment || !isActive(experiment.status)) return "\u2013";
    const left = experiment.time_left, t = formatTimeLeft(left, Date.now() - fetchedAt);
    const why = [left && left.unknown_stages > 0 ? `${left.unknown_stages} stages of kinds not yet timed here` : "",
                 left && left.queue_bound ? "plus the batch queue's waits: how many stages run at once is the cluster's" : ""];
    return why.some(Boolean) ? `${t} (${why.filter(Boolean).join("; ")})` : t;
  };
  const stageLeftText = (s) => (s.time_left === null ? "unknown" : formatTimeLeft(s.time_left, Date.now() - fetchedAt));
  const renderGraph = () => {
    clear(graph).append(stages.length ? stageGraph(stages, selected, (s) => { selected = s; userPicked = true; renderGraph(); loadMetrics(); loadEvaluation(); })
                                      : el("p", { class: "muted" }, "No stages."));
    const options = stages.map((s) => el("option", { value: s.id, selected: s.id === selected || null }, `${s.label || s.id} (${s.status})`));
    clear(stagePicker).append(...options);
  };
  // Until the user picks a stage, follow the work: the running training stage (the one
  // with curves), else the latest finished one, else whatever runs (dataset, eval).
  const pickDefaultStage = () => {
    if (userPicked && stages.some((s) => s.id === selected)) return;
    const trains = stages.filter((s) => TRAINING_KINDS.has(s.kind));
    const byFinish = (a, b) => (a.finished_at || 0) - (b.finished_at || 0);
    const pick = trains.find((s) => s.status === "running") ||
                 trains.filter((s) => s.status === "done").sort(byFinish).pop() ||
                 stages.find((s) => s.status === "running") || stages[0] || {};
    const previous = selected;
    selected = pick.id || null;
    // The first pick's curves come with the page's initial load; later moves fetch their own.
    if (previous && selected && selected !== previous) loadMetrics().catch(() => {});
  };
  const loadMetrics = async () => {
    if (!selected) return;
    const stage = selected;
    const data = (await api(`${base}/metrics?stage=${encodeURIComponent(stage)}`)).metrics[stage] || {};
    if (stage !== selected) return;
    const label = (stages.find((s) => s.id === stage) || {}).label || stage;
    curvesTitle.textContent = `Training curves \u2014 ${label}`;
    const names = Object.keys(data).sort();
    const file = (n) => `gwrl-${id}-stage${stage}-${n.replace(/[^\w.-]+/g, "_")}`;
    clear(curves).append(...(names.length ? names.map((n) => {
      const box = el("div", { class: "chart", "data-metric": n });
      box.append(el("div", { class: "chart-tools" }, chartDownloads(() => box.querySelector("svg"), file(n))), lineChart(n, data[n]));
      return box;
    }) : [el("p", { class: "muted" }, "This stage has recorded no metrics yet.")]));
    const q = `?stage=${encodeURIComponent(stage)}`;
    clear(exports).append("metrics of this stage: ",
      el("a", { class: "button secondary small", id: "metrics-csv", href: `${base}/metrics.csv${q}`, download: `gwrl-${id}-stage${stage}-metrics.csv` }, "CSV"),
      el("a", { class: "button secondary small", id: "metrics-json", href: `${base}/metrics${q}&full=true`, download: `gwrl-${id}-stage${stage}-metrics.json` }, "JSON"),
      " of every stage: ",
      el("a", { class: "button secondary small", id: "metrics-all-csv", href: `${base}/metrics.csv`, download: `gwrl-${id}-metrics.csv` }, "CSV"),
      el("a", { class: "button secondary small", id: "metrics-all-json", href: `${base}/metrics?full=true`, download: `gwrl-${id}-metrics.json` }, "JSON"),
      ...(EVALUATED_KINDS.has((stages.find((s) => s.id === stage) || {}).kind) ?
        [" ", el("a", { class: "button small", id: "explore-latents", href: `#/latents/${encodeURIComponent(id)}/${encodeURIComponent(stage)}` }, "Explore its latents")] : []));
  };
  // The selected stage's eval.json, once it is done (kept while the selection stays).
  const loadEvaluation = async () => {
    const stage = stages.find((s) => s.id === selected);
    const note = (text) => { delete evaluation.dataset.stage; clear(evaluation).append(el("p", { class: "muted" }, text)); };
    if (!stage || !EVALUATED_KINDS.has(stage.kind)) return note("Pick a VAE, GW or AVAE stage to see its held-out evaluation.");
    if (stage.status !== "done") return note("The evaluation appears when the stage finishes.");
    if (evaluation.dataset.stage === stage.id) return;
    let data;
    try {
      data = (await api(`${base}/stages/${encodeURIComponent(stage.id)}/evaluation`)).evaluation;
    } catch (error) {
      if (stage.id !== selected) return;
      if (error.status === 404) return note("This stage saved no evaluation.");
      clear(evaluation).append(errorBanner(error));
      return;
    }
    if (stage.id !== selected) return;
    evaluation.dataset.stage = stage.id;
    clear(evaluation).append(...evaluationView(data));
  };
  const loadArtifacts = async () => {
    const list = (await api(`${base}/artifacts`)).artifacts;
    const key = list.map((a) => a.name).join("|");
    if (key === artifactNames) return;
    artifactNames = key;
    clear(gallery);
    if (!list.length) { gallery.append(el("p", { class: "muted" }, "No pictures yet: the VAE and GW stages save them when they finish.")); return; }
    const kinds = [...new Set(list.map((a) => a.kind || "other"))];
    for (const kind of kinds) {
      gallery.append(el("h3", {}, KIND_TITLE[kind] || kind));
      gallery.append(el("div", { class: "gallery", "data-kind": kind }, list.filter((a) => (a.kind || "other") === kind).map((a) =>
        el("figure", {}, el("img", { src: `${base}/artifacts/${a.name.split("/").map(encodeURIComponent).join("/")}`, alt: a.caption || a.name, loading: "lazy" }),
           el("figcaption", {}, `${a.stage ? `${a.stage}: ` : ""}${a.caption || a.name}`)))));
    }
  };
  const refresh = async () => {
    try {
      [experiment, stages] = await Promise.all([api(base), api(`${base}/stages`).then((r) => r.stages)]);
      fetchedAt = Date.now();
      pickDefaultStage();
      renderHeader();
      renderGraph();
      loadEvaluation();
      clear(message);
    } catch (error) {
      clear(message).append(errorBanner(error));
    }
  };
  stagePicker.addEventListener("change", () => { selected = stagePicker.value; userPicked = true; renderGraph(); loadMetrics(); loadEvaluation(); });

  experiment = await api(base);  // a 404 here shows as the page's error
  await refresh();
  await Promise.all([loadMetrics(), loadArtifacts()]).catch((e) => message.append(errorBanner(e)));

  const timers = {};
  const later = (name, fn, ms) => { timers[name] ||= setTimeout(() => { timers[name] = null; fn(); }, ms); };
  const stop = onServerEvent((type, data) => {
    if ((data.experiment || data.id) !== id) return;
    if (type === "removed") { location.hash = "#/experiments"; return; }
    if (type === "experiment" || type === "stage") later("refresh", refresh, 250);
    if (type === "metric" && (!data.stage || data.stage === selected)) later("metrics", () => loadMetrics().catch(() => {}), 700);
    if (type === "artifact" || type === "stage") later("artifacts", () => loadArtifacts().catch(() => {}), 500);
  });
  // Also poll slowly, in case the event stream was down for a while.
  const poll = setInterval(() => {
    if (experiment && isActive(experiment.status)) {
      refresh(); loadMetrics().catch(() => {}); loadArtifacts().catch(() => {});
    }
  }, 3000);
  // The clocks tick every second between updates.
  const ticker = setInterval(() => {
    const cell = header.querySelector("[data-duration]");
    if (cell && experiment) cell.textContent = formatDuration(elapsed(experiment));
    const left = header.querySelector("[data-time-left]");
    if (left) left.textContent = timeLeftText();
    for (const span of header.querySelectorAll("[data-stage-left]")) {
      const s = stages.find((x) => x.id === span.dataset.stageLeft);
      if (s) span.textContent = stageLeftText(s);
    }
  }, 1000);
  return { node, teardown: () => { stop(); clearInterval(poll); clearInterval(ticker); Object.values(timers).forEach(clearTimeout); } };
}
