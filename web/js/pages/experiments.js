// The experiments table: status, progress, start time and duration of every experiment,
// kept current by server events.
import { api, clear, el, elapsed, errorBanner, formatDuration, formatTime, progressBar, statusBadge } from "../util.js";
import { onServerEvent } from "../app.js";

function row(e) {
  const link = `#/experiment/${encodeURIComponent(e.id)}`;
  return el("tr", { "data-experiment": e.id, "data-status": e.status },
    el("td", {}, el("a", { href: link }, e.name || e.id), el("div", { class: "hint" }, e.id)),
    el("td", {}, e.preset || "\u2013"),
    el("td", {}, statusBadge(e.status)),
    el("td", {}, progressBar(e.progress, e.status),
       e.stages ? el("div", { class: "hint" }, `${e.stages.done} of ${e.stages.total} stages done${e.stages.failed ? `, ${e.stages.failed} failed` : ""}`) : null),
    el("td", {}, formatTime(e.started_at || e.created_at)),
    el("td", { class: "num", "data-duration": "" }, formatDuration(elapsed(e))),
    el("td", {}, el("a", { href: link }, "stages"), " \u00B7 ",
       el("a", { href: `#/results/${encodeURIComponent(e.id)}` }, "results")));
}

export async function experimentsView() {
  const body = el("tbody");
  const message = el("div");
  const node = el("section", {},
    el("div", { class: "row" }, el("h1", {}, "Experiments"), el("span", { class: "spacer" }),
       el("a", { class: "button", href: "#/launch" }, "+ Launch an experiment")),
    message,
    el("table", { class: "data", id: "experiments" },
       el("thead", {}, el("tr", {}, ["Experiment", "Preset", "Status", "Progress", "Started", "Duration", ""]
         .map((h, i) => el("th", { class: i === 5 ? "num" : null }, h)))),
       body));
  let experiments = [];
  const render = () => {
    clear(body);
    if (!experiments.length)
      body.append(el("tr", {}, el("td", { colspan: 7, class: "muted" }, "No experiments yet. ",
                                  el("a", { href: "#/launch" }, "Launch one"), ".")));
    const sorted = [...experiments].sort((a, b) => (b.created_at || 0) - (a.created_at || 0));
    for (const e of sorted) body.append(row(e));
  };
  const load = async () => {
    try {
      experiments = (await api("/api/experiments")).experiments;
      clear(message);
      render();
    } catch (error) {
      clear(message).append(errorBanner(error));
    }
  };
  await load();
  let pending = null;
  const stop = onServerEvent((type, data) => {
    if (type === "experiment" && data.id) {
      const i = experiments.findIndex((e) => e.id === data.id);
      if (i >= 0 && data.status) { experiments[i] = { ...experiments[i], ...data }; render(); return; }
    }
    if (type === "experiment" || type === "removed")
      pending ||= setTimeout(() => { pending = null; load(); }, 300);
  });
  const ticker = setInterval(() => {
    for (const tr of body.querySelectorAll("tr[data-experiment]")) {
      const e = experiments.find((x) => x.id === tr.dataset.experiment);
      const cell = tr.querySelector("[data-duration]");
      if (e && cell) cell.textContent = formatDuration(elapsed(e));
    }
  }, 1000);
  return { node, teardown: () => { stop(); clearInterval(ticker); clearTimeout(pending); } };
}
