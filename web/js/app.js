// The dashboard's entry point: a hash router over the views in web/js/pages/ and one
// shared server-sent-event stream (/api/events) that views subscribe to for live updates.
import { clear, el, errorBanner } from "./util.js";
import { experimentsView } from "./pages/experiments.js";
import { launchView } from "./pages/launch.js";
import { experimentView } from "./pages/experiment.js";
import { resultsView } from "./pages/results.js";
import { episodeView } from "./pages/episode.js";
import { latentsView } from "./pages/latents.js";
import { curvesView } from "./pages/curves.js";
import { compareView } from "./pages/compare.js";

const listeners = new Set();

// Calls fn(type, data) for every server event until the returned function is called.
export function onServerEvent(fn) {
  listeners.add(fn);
  return () => listeners.delete(fn);
}

function connectEvents() {
  const status = document.getElementById("connection");
  const source = new EventSource("/api/events");
  source.onopen = () => { status.textContent = "\u25CF live"; status.classList.add("live"); };
  source.onerror = () => { status.textContent = "\u25CB reconnecting"; status.classList.remove("live"); };
  for (const type of ["experiment", "stage", "metric", "artifact", "results", "removed"]) {
    source.addEventListener(type, (event) => {
      let data = {};
      try { data = JSON.parse(event.data); } catch { return; }
      for (const fn of [...listeners]) fn(type, data);
    });
  }
}

const routes = [
  [/^#\/experiments$/, "experiments", () => experimentsView()],
  [/^#\/launch$/, "launch", () => launchView()],
  [/^#\/experiment\/([^/]+)$/, "experiments", (m) => experimentView(decodeURIComponent(m[1]))],
  [/^#\/results$/, "results", () => resultsView(null)],
  [/^#\/results\/([^/]+)$/, "results", (m) => resultsView(decodeURIComponent(m[1]))],
  [/^#\/latents$/, "latents", () => latentsView(null, null)],
  [/^#\/latents\/([^/]+)$/, "latents", (m) => latentsView(decodeURIComponent(m[1]), null)],
  [/^#\/latents\/([^/]+)\/([^/]+)$/, "latents", (m) => latentsView(decodeURIComponent(m[1]), decodeURIComponent(m[2]))],
  [/^#\/curves(\?.*)?$/, "curves", () => curvesView()],
  [/^#\/compare$/, "compare", () => compareView(null, null)],
  [/^#\/compare\/([^/]+)\/([^/]+)$/, "compare", (m) => compareView(decodeURIComponent(m[1]), decodeURIComponent(m[2]))],
  [/^#\/episode$/, "episode", () => episodeView(null)],
  [/^#\/episode\/([^/]+)$/, "episode", (m) => episodeView(decodeURIComponent(m[1]))],
];

let teardown = null;
let generation = 0;

async function route() {
  const mine = ++generation;
  const hash = location.hash || "#/experiments";
  if (teardown) { try { teardown(); } catch { /* a view's cleanup must not block the next */ } }
  teardown = null;
  const view = clear(document.getElementById("view"));
  for (const [pattern, nav, make] of routes) {
    const match = hash.match(pattern);
    if (!match) continue;
    for (const a of document.querySelectorAll("nav a"))
      a.classList.toggle("active", a.dataset.nav === nav);
    try {
      const page = await make(match);
      if (mine !== generation) {  // the user moved on while this view loaded
        if (page.teardown) page.teardown();
        return;
      }
      view.append(page.node);
      teardown = page.teardown || null;
    } catch (error) {
      if (mine === generation) view.append(errorBanner(error));
    }
    return;
  }
  view.append(el("h1", {}, "Not found"), el("p", {}, el("a", { href: "#/experiments" }, "Back to the experiments")));
}

window.addEventListener("hashchange", route);
connectEvents();
route();
