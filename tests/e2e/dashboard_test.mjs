// End-to-end test of the dashboard in headless Chromium, against the real gwrl binary:
// starts `gwrl serve` on a free port with a temporary data directory, launches a tiny
// experiment from the form, waits for its progress to reach done, checks the Figure 3
// bar chart, plays a live episode frame and downloads the results CSV.
// usage: node --experimental-websocket dashboard_test.mjs path/to/gwrl [screenshot-dir]
import { spawn } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { cpus, tmpdir } from "node:os";
import { join } from "node:path";
import { launchChromium, Page } from "./cdp.mjs";
import { TINY_EXPERIMENT } from "./tiny_experiment.mjs";

const [binary, shotDir] = process.argv.slice(2);
if (!binary) { console.error("usage: dashboard_test.mjs GWRL_BINARY [SCREENSHOT_DIR]"); process.exit(2); }
// Every temporary file of this test (the server's data, the downloads, Chromium's profile)
// lies under one directory, TMPDIR of this process and its children, removed at exit on
// pass and fail, and on a stop by signal; the server and Chromium are killed first.
const scratch = mkdtempSync(join(tmpdir(), "gwrl-e2e-"));
process.env.TMPDIR = scratch;
const children = [];
// Each {child, kill}: the process and what stops it with everything it started.
async function stopChildren() {
  await Promise.all(children.filter(({ child }) => child.exitCode === null && child.signalCode === null)
    .map(({ child, kill }) => new Promise((r) => { child.once("exit", r); kill(); setTimeout(r, 5000); })));
}
process.on("exit", () => {
  try { rmSync(scratch, { recursive: true, force: true, maxRetries: 10 }); } catch (e) { console.error(`[e2e] could not remove ${scratch}: ${e.message}`); }
});
for (const [sig, n] of [["SIGINT", 2], ["SIGTERM", 15], ["SIGHUP", 1]])
  process.on(sig, () => { stopChildren().finally(() => process.exit(128 + n)); });
const log = (...a) => console.log(`[e2e ${((Date.now() - t0) / 1000).toFixed(1)}s]`, ...a);
const t0 = Date.now();

function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.listen(0, "127.0.0.1", () => { const { port } = s.address(); s.close(() => resolve(port)); });
    s.on("error", reject);
  });
}

function check(condition, message) { if (!condition) throw new Error(`check failed: ${message}`); }

// Pairs of text labels of each chart matching `selector` whose boxes intersect (by more
// than half a pixel), and labels that stick out of their chart.
const LABEL_CLASHES = (selector) => `(() => {
  const out = [];
  for (const chart of document.querySelectorAll(${JSON.stringify(selector)})) {
    const frame = chart.getBoundingClientRect();
    const boxes = [...chart.querySelectorAll("text")].map((t) => ({ text: t.textContent, b: t.getBoundingClientRect() }))
                                                      .filter((x) => x.b.width > 0 && x.b.height > 0);
    const e = 0.5;
    for (const { text, b } of boxes)
      if (b.left < frame.left - e || b.right > frame.right + e || b.top < frame.top - e || b.bottom > frame.bottom + e)
        out.push(text + " outside the chart");
    for (let i = 0; i < boxes.length; ++i) for (let j = i + 1; j < boxes.length; ++j) {
      const a = boxes[i].b, b = boxes[j].b;
      if (a.left < b.right - e && b.left < a.right - e && a.top < b.bottom - e && b.top < a.bottom - e)
        out.push(JSON.stringify(boxes[i].text) + " overlaps " + JSON.stringify(boxes[j].text));
    }
  }
  return out;
})()`;

// For each numeric column of a table: the set of decimal counts its numbers use.
const COLUMN_DECIMALS = (selector) => `(() => {
  const rows = [...document.querySelectorAll(${JSON.stringify(selector)} + " tbody tr")];
  const heads = [...document.querySelectorAll(${JSON.stringify(selector)} + " thead th")];
  const out = {};
  heads.forEach((h, c) => {
    if (!h.classList.contains("num")) return;
    const used = new Set(rows.map((r) => r.children[c].textContent.trim()).filter((t) => /^[-+\u2212]?\\d/.test(t))
                             .map((t) => (t.split(".")[1] || "").length));
    out[h.textContent] = [...used];
  });
  return out;
})()`;

// Checks that each numeric column of the table has one precision, and that `columns` are
// among them with numbers in them; returns {column: decimals}.
async function oneDecimalsPerColumn(page, selector, columns) {
  const decimals = await page.eval(COLUMN_DECIMALS(selector));
  for (const [column, used] of Object.entries(decimals)) check(used.length <= 1, `${selector} column ${column} mixes ${used} decimals`);
  for (const column of columns) check(decimals[column] && decimals[column].length === 1, `${selector}: no one precision read from column ${column}: ${JSON.stringify(decimals)}`);
  return Object.fromEntries(Object.entries(decimals).map(([k, v]) => [k, v[0]]));
}

// A PNG's signature and a non-empty IHDR; returns the bytes with width and height set.
function checkPng(bytes, what) {
  check(bytes.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])), `${what}: not a PNG`);
  bytes.width = bytes.readUInt32BE(16);
  bytes.height = bytes.readUInt32BE(20);
  check(bytes.width > 50 && bytes.height > 50, `${what}: PNG ${bytes.width}x${bytes.height}`);
}

// Fills the launch form with the tiny experiment (its preset already chosen).
async function fillLaunchForm(page, name, numbers) {
  await page.eval(`document.querySelector("#name").value = ${JSON.stringify(name)}; true`);
  for (const [key, values] of Object.entries(TINY_EXPERIMENT.choices))
    await page.eval(`(() => { const want = ${JSON.stringify(values)};
      const boxes = [...document.querySelectorAll('input[type=checkbox][name="${key}"]')];
      if (!boxes.length) throw new Error("no choices for ${key}");
      for (const b of boxes) b.checked = want.includes(b.value); return true; })()`);
  for (const [key, value] of Object.entries(numbers))
    await page.eval(`(() => { const i = document.querySelector('[data-field="config.${key}"]');
      if (!i) throw new Error("no field ${key}"); i.value = ${JSON.stringify(String(value))};
      i.dispatchEvent(new Event("change", { bubbles: true })); return true; })()`);
  for (const [grid, value] of Object.entries(TINY_EXPERIMENT.grids))
    await page.eval(`(() => { const i = document.querySelector('[data-field="config.robustness.${grid}"]');
      if (!i) throw new Error("no grid field ${grid}"); i.value = ${JSON.stringify(value)}; return true; })()`);
}

async function setWidth(page, width) {
  await page.send("Emulation.setDeviceMetricsOverride", { width, height: 900, deviceScaleFactor: 1, mobile: false });
  await new Promise((r) => setTimeout(r, 150));
}

async function main() {
  const data = mkdtempSync(join(tmpdir(), "gwrl-e2e-data-"));
  const downloads = mkdtempSync(join(tmpdir(), "gwrl-e2e-downloads-"));
  const port = await freePort();
  // A server without Slurm's tools in PATH (it runs no other program): the form offers no
  // executor choice (tests/slurm drives that choice through the API on a real cluster).
  // Its job runner as a user gets it: no --jobs. OpenMP's threads sleep when they wait
  // (OMP_WAIT_POLICY=passive): on this shared 2-core machine, under other work, spinning
  // made the AVAE's two threads up to 7 times slower than one (84 s against 12 s), and the
  // test's run time a lottery; results do not depend on it.
  const emptyPath = mkdtempSync(join(scratch, "path-"));
  const server = spawn(binary, ["serve", "--host", "127.0.0.1", "--port", String(port), "--data", data],
                       { stdio: ["ignore", "pipe", "pipe"], env: { ...process.env, PATH: emptyPath, OMP_WAIT_POLICY: "passive" } });
  children.push({ child: server, kill: () => server.kill("SIGKILL") });
  let serverLog = "";
  server.stdout.on("data", (c) => { serverLog += c; });
  server.stderr.on("data", (c) => { serverLog += c; });
  const base = `http://127.0.0.1:${port}`;
  let chromium = null;
  const shot = async (page, name, selector = null) => {
    if (!shotDir) return;
    mkdirSync(shotDir, { recursive: true });
    await page.screenshot(join(shotDir, `${name}.png`), { selector });
  };
  try {
    for (let i = 0; ; ++i) {
      try { if ((await fetch(`${base}/api/health`)).ok) break; } catch { /* not up yet */ }
      if (i > 100 || server.exitCode !== null) throw new Error(`gwrl serve did not come up:\n${serverLog}`);
      await new Promise((r) => setTimeout(r, 100));
    }
    log("server up on", base);
    chromium = await launchChromium();
    children.push(chromium);
    await chromium.browser.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: downloads, eventsEnabled: true });
    const page = await Page.open(chromium.browser, `${base}/#/launch`);
    // Clicks `selector` and returns the downloaded file's text (or PNG size) once Chromium
    // has written it; `suffix` must end its name.
    let seen = new Set();
    const download = async (selector, ext, suffix = null, png = false) => {
      const finished = new Promise((resolve, reject) => {
        const timer = setTimeout(() => reject(new Error(`the download from ${selector} did not finish`)), 20000);
        const off = chromium.browser.on((msg) => {
          if (msg.method !== "Browser.downloadProgress") return;
          if (msg.params.state === "completed") { clearTimeout(timer); off(); resolve(); }
          if (msg.params.state === "canceled") { clearTimeout(timer); off(); reject(new Error(`download from ${selector} canceled`)); }
        });
      });
      await page.click(selector);
      await finished;
      const fresh = readdirSync(downloads).filter((f) => !seen.has(f) && f.endsWith(ext));
      check(fresh.length === 1, `one new ${ext} download from ${selector}: ${fresh}`);
      seen.add(fresh[0]);
      if (suffix) check(fresh[0].endsWith(suffix), `download name ${fresh[0]}`);
      const bytes = readFileSync(join(downloads, fresh[0]));
      return png ? bytes : bytes.toString("utf8");
    };

    // 1. Launch a tiny experiment from the form.
    await page.waitFor(`document.querySelector("#launch-form input[type=number]")`, { what: "the launch form" });
    // The form's fields come from /api/options: a checkbox per choice of each list the
    // experiment table declares (environments, regimes, ...), and in "All settings" one
    // field per setting of every family's table but the nested tables and those the form
    // shows above (the step budgets and the experiment table's, but for its switches, at
    // the config's top level), each bound to its config path: the robustness block's
    // episodes and grids too.
    const options = await (await fetch(`${base}/api/options`)).json();
    const shown = new Set(options.numbers.map((n) => n.key));
    const expected = [];
    for (const [family, settings] of Object.entries(options.settings))
      for (const s of settings)
        if (family === "experiment") {
          if (s.type === "bool") expected.push(`config.${s.name}`);  // models_per_seed
        } else if (s.type !== "table" && !shown.has(`${family}.${s.name}`)) expected.push(`config.${family}.${s.name}`);
    check(expected.includes("config.models_per_seed"), "the experiment's switch is on the form");
    const fields = await page.eval(`[...document.querySelectorAll("#launch-form .all-settings [data-field]")].map((n) => n.dataset.field)`);
    check(expected.length > 20 && JSON.stringify(fields) === JSON.stringify(expected),
          `"All settings" fields ${fields.length} of /api/options' ${expected.length}: ${fields.filter((f) => !expected.includes(f))} extra, ${expected.filter((f) => !fields.includes(f))} missing`);
    for (const s of options.settings.experiment.filter((x) => x.type === "choice_list")) {
      const boxes = await page.eval(`[...document.querySelectorAll('#launch-form input[type=checkbox][data-field="config.${s.name}"]')].map((b) => b.value)`);
      check(JSON.stringify(boxes) === JSON.stringify(s.choices), `${s.name}: checkboxes ${boxes}, choices ${s.choices}`);
    }
    check(["switch_steps", "flicker", "noise"].every((g) => fields.includes(`config.robustness.${g}`)),
          `no robustness grid fields: ${fields.filter((f) => f.startsWith("config.robustness"))}`);
    check(options.executor && options.executor.slurm === false && options.executor.default.kind === "local",
          `/api/options executor without sbatch: ${JSON.stringify(options.executor && { ...options.executor, settings: undefined })}`);
    check(await page.eval(`!document.querySelector("#executor-kind") && !document.querySelector('[data-field^="config.executor"]')`),
          "the form offers an executor choice although the server has no sbatch");
    log(`launch form: ${fields.length} fields in "All settings", as /api/options lists them; no executor choice without sbatch`);
    // serve's default runs as many stages at once as `gwrl run` does: one per core.
    const defaults = await (await fetch(`${base}/api/estimate`, { method: "POST", headers: { "Content-Type": "application/json" },
                                                                   body: JSON.stringify({ preset: TINY_EXPERIMENT.preset }) })).json();
    check(defaults.concurrency === cpus().length, `serve without --jobs runs ${defaults.concurrency} stages at once on ${cpus().length} cores`);
    log(`serve without --jobs: ${defaults.concurrency} stages at once, ${cpus().length} cores`);
    await page.eval(`document.querySelector("#preset").value = ${JSON.stringify(TINY_EXPERIMENT.preset)};
                     document.querySelector("#preset").dispatchEvent(new Event("change")); true`);
    // A bad value first: the form must say what is wrong next to the field.
    await page.eval(`(() => { const i = document.querySelector('[data-field="config.${TINY_EXPERIMENT.badField}"]'); i.value = "-1"; return true; })()`);
    await page.click("#launch");
    const fieldError = await page.waitFor(`document.querySelector('[data-error-for="config.${TINY_EXPERIMENT.badField}"]').textContent`,
                                          { what: "a validation message next to the field" });
    log("validation message:", fieldError);
    await shot(page, "launch-invalid");
    await fillLaunchForm(page, "e2e tiny", TINY_EXPERIMENT.numbers);
    // The failing-sensor grids are fields of their own, checked by the robustness table's
    // ranges here and by the server's validation, whose errors name the JSON path.
    const gridError = async (grid, value, what) => {
      const before = await page.eval(`(() => { const i = document.querySelector('[data-field="config.robustness.${grid}"]');
        const v = i.value; i.value = ${JSON.stringify(value)}; return v; })()`);
      await page.click("#launch");
      const text = await page.waitFor(`document.querySelector('[data-error-for="config.robustness.${grid}"]').textContent`,
                                      { what });
      await page.eval(`document.querySelector('[data-field="config.robustness.${grid}"]').value = ${JSON.stringify(before)}; true`);
      return text;
    };
    const rangeError = await gridError("flicker", "0.2,1.5", "a range message next to the flicker grid");
    check(/between 0 and 1/.test(rangeError), `flicker grid range message: ${rangeError}`);
    const twice = await gridError("flicker", "0.2,0.2", "the server's message next to the flicker grid");
    check(twice.includes("config.robustness.flicker[1]") && /twice/.test(twice), `flicker grid server message: ${twice}`);
    const unused = await gridError("noise", "0.1", "the server's message next to the noise grid");
    check(unused.includes("config.robustness.noise"), `noise grid without noise chosen: ${unused}`);
    log("robustness grid messages:", rangeError, "|", twice, "|", unused);
    await shot(page, "launch");
    await page.click("#launch");
    const id = await page.waitFor(`(location.hash.match(/^#\\/experiment\\/(.+)$/) || [])[1]`, { what: "the experiment page" });
    log("launched experiment", id);
    const launched = await (await fetch(`${base}/api/experiments/${id}`)).json();
    check(JSON.stringify(launched.config.robustness.flicker) === JSON.stringify([0.2, 0.6]),
          `the flicker grid typed in the form: ${JSON.stringify(launched.config.robustness)}`);
    check(launched.config.environments["simple-shapes"].avae.steps === TINY_EXPERIMENT.numbers["avae.steps"],
          `the AVAE steps typed in the form: ${JSON.stringify(launched.config.environments["simple-shapes"].avae)}`);

    // 2. Watch its progress reach done on the experiment page.
    await page.waitFor(`document.querySelector("#stage-graph svg g.node")`, { what: "the stage graph" });
    await shot(page, "experiment-running");
    // While it runs, the header shows an estimate of the time left (from progress rates and,
    // for pending stages, stages of the same kind this store has timed).
    // Each sample: the header's time left, then each running stage's line.
    const status = await page.waitFor(`(() => { const b = document.querySelector("#experiment-header .badge");
        const t = b ? b.textContent : ""; if (/done|failed|cancelled/.test(t)) return t;
        const left = document.querySelector("#time-left");
        const stages = [...document.querySelectorAll("#running-stages li")].map((li) => li.textContent);
        window.__estimates = [...(window.__estimates || []), [left ? left.textContent : "", ...stages]];
        return ""; })()`,
        { timeout: TINY_EXPERIMENT.timeoutMs, interval: 250, what: "the experiment to finish" });
    const samples = await page.eval(`window.__estimates || []`);
    const timed = [...new Set(samples.map((x) => x[0]).filter((e) => /[\u2248\u2265] \d/.test(e)))];
    log(`time left seen ${timed.length} times, e.g.`, JSON.stringify(timed.slice(-3)));
    // A stage of a kind this store has not timed gets an estimate of its own once it has run
    // 2 s (its progress rate; src/experiment/time_left.cpp), and the server's view of a running
    // experiment may be a second old: the tiny experiment's long stage runs long enough for
    // the page to show one (the estimator itself is unit-tested in
    // tests/experiment/time_left_test.cpp).
    const stageLines = samples.flatMap((x) => x.slice(1));
    const stageTimed = [...new Set(stageLines.filter((e) => /time left [\u2248\u2265] \d/.test(e)))];
    const perStage = {};
    for (const line of stageLines) perStage[line.split(":")[0]] = (perStage[line.split(":")[0]] || 0) + 1;
    check(timed.length > 0, `no experiment time-left estimate shown: ${samples.slice(0, 8).map((x) => x[0]).join("; ")}`);
    check(stageTimed.length > 0, `no stage time-left estimate in ${samples.length} samples, stages seen ${JSON.stringify(perStage)}: ${stageLines.slice(-8).join("; ")}`);
    const longTimed = stageTimed.filter((e) => e.startsWith(TINY_EXPERIMENT.longStage));
    log(`stage time left seen ${stageTimed.length} times (${longTimed.length} for ${TINY_EXPERIMENT.longStage}) in ${samples.length} samples, e.g.`, JSON.stringify(stageTimed.slice(-2)));
    await shot(page, "experiment-ended");
    if (!/done/.test(status)) {
      const errors = await page.eval(`[...document.querySelectorAll("#stage-graph g.node title")].map((t) => t.textContent).filter((t) => /failed|blocked/.test(t)).slice(0, 5)`);
      check(false, `experiment ended '${status}':\n${errors.join("\n")}\n${serverLog}`);
    }
    const pct = await page.eval(`document.querySelector("#experiment-progress [role=progressbar]").getAttribute("aria-valuenow")`);
    check(pct === "100", `progress bar at ${pct}%`);
    const stageStates = await page.eval(`[...document.querySelectorAll("#stage-graph g.node")].map((n) => n.dataset.status)`);
    check(stageStates.length > 0 && stageStates.every((s) => s === "done"), `stages: ${stageStates}`);
    await page.waitFor(`document.querySelector("#curves svg path")`, { what: "a training curve" });
    // The gallery's images are loading="lazy", and the headless viewport never scrolls to
    // most of them; make them eager so every one has to load (and decode) for the check.
    await page.waitFor(`(() => { const imgs = [...document.querySelectorAll("#artifacts img")];
        imgs.forEach((i) => { i.loading = "eager"; });
        return imgs.length > 0 && imgs.every((i) => i.complete && i.naturalWidth > 0); })()`,
                       { what: "the artifact images" });
    // The VAE stage's held-out evaluation shows the linear probe beside its constant baseline.
    await page.eval(`(() => { const p = document.querySelector("#stage-picker");
        const o = [...p.options].find((x) => x.textContent.startsWith("vae/"));
        p.value = o.value; p.dispatchEvent(new Event("change")); return true; })()`);
    const probeRows = await page.waitFor(`(() => { const rows = [...document.querySelectorAll("#probe-table tbody tr")];
        return rows.length ? rows.map((r) => r.dataset.metric) : null; })()`, { what: "the VAE's probe table" });
    check(probeRows.includes("class_accuracy") && probeRows.includes("x_px"), `probe rows: ${probeRows}`);
    const probeDecimals = await oneDecimalsPerColumn(page, "#probe-table", ["probe", "constant", "ideal code"]);
    log("probe table decimals", JSON.stringify(probeDecimals));
    await shot(page, "experiment-vae-evaluation");
    const metricsCsv = (await download("#metrics-all-csv", ".csv", "-metrics.csv")).trim().split(/\r?\n/);
    check(metricsCsv[0] === "stage,stage_key,metric,step,value" && metricsCsv.length > 10, `metrics CSV: ${metricsCsv.slice(0, 3)}`);
    const curveSvg = await download("#curves .chart-tools [data-download=svg]", ".svg");
    check(curveSvg.includes("<path"), "a curve as SVG");
    const vaeStage = await page.eval(`document.querySelector("#stage-picker").value`);
    log("metrics CSV:", metricsCsv.length - 1, "points");
    // The same points as JSON, every stage's and the selected stage's alone: each CSV row
    // (stage, key, metric, step, value) is a point of the JSON.
    const csvPoints = metricsCsv.slice(1).map((l) => l.split(","));
    const sameAsCsv = (json, rows, what) => {
      const points = new Map();
      for (const [stage, series] of Object.entries(json.metrics))
        for (const [metric, pts] of Object.entries(series)) for (const [step, value] of pts) points.set(`${stage}|${metric}|${step}`, value);
      check(points.size === rows.length && rows.length > 0, `${what}: ${points.size} points, the CSV ${rows.length}`);
      for (const [stage, , metric, step, value] of rows) {
        const v = points.get(`${stage}|${metric}|${step}`);
        check(v !== undefined && Math.abs(v - Number(value)) <= 1e-9 * Math.max(1, Math.abs(v)), `${what}: ${stage} ${metric} at ${step}: ${v}, the CSV ${value}`);
      }
    };
    sameAsCsv(JSON.parse(await download("#metrics-all-json", ".json", `gwrl-${id}-metrics.json`)), csvPoints, "every stage's metrics JSON");
    const stageMetrics = JSON.parse(await download("#metrics-json", ".json", `-stage${vaeStage}-metrics.json`));
    check(JSON.stringify(Object.keys(stageMetrics.metrics)) === JSON.stringify([vaeStage]), `stage metrics JSON of stages ${Object.keys(stageMetrics.metrics)}`);
    sameAsCsv(stageMetrics, csvPoints.filter((r) => r[0] === vaeStage), "the VAE stage's metrics JSON");
    log("metrics JSON: every stage's and the VAE stage's, point for point the CSV's");
    log("experiment done:", stageStates.length, "stages");
    await shot(page, "experiment-done");

    // 3. The experiments table lists it as done.
    await page.eval(`location.hash = "#/experiments"; true`);
    const row = await page.waitFor(`(() => { const r = document.querySelector('tr[data-experiment="${id}"]'); return r && r.dataset.status; })()`,
                                   { what: "the experiments table row" });
    check(row === "done", `table row status ${row}`);
    await shot(page, "experiments");

    // 4. Results: Figure 3 bars and the CSV download.
    await page.eval(`location.hash = "#/results/${id}"; true`);
    const bars = await page.waitFor(`document.querySelectorAll("#figure3 g.bar").length`, { what: "Figure 3 bars" });
    const sections = await page.eval(`[...new Set([...document.querySelectorAll("#figure3 g.bar")].map((b) => b.dataset.section))]`);
    log("figure 3:", bars, "bars in sections", sections.join(", "));
    check(sections.includes("cross-modal"), `no cross-modal bars (${sections})`);
    // The failing-sensor figure (the experiment has a robustness block), drawn by the server.
    await page.waitFor(`(() => { const i = document.querySelector(".chart.robustness img"); return i && i.complete && i.naturalWidth > 0; })()`,
                       { what: "the failing-sensor figure" });
    const robustRows = await page.eval(`[...document.querySelectorAll("#results-table tbody tr")].filter((r) => /^(switch@|flicker )/.test(r.children[4].textContent)).length`);
    check(robustRows > 0, "no failing-sensor rows in the results table");
    const flickerLevels = await page.eval(`[...new Set([...document.querySelectorAll("#results-table tbody tr")].map((r) => r.children[4].textContent).filter((t) => t.startsWith("flicker ")))].sort()`);
    check(JSON.stringify(flickerLevels) === JSON.stringify(["flicker 0.2", "flicker 0.6"]), `flicker rows: ${flickerLevels}`);
    // Figure 3's bars: the table's rows but the failing-sensor ones (listed after them).
    const tableRows = await page.eval(`document.querySelectorAll("#results-table tbody tr").length`) - robustRows;
    // Figure 3's labels never overlap nor leave their chart, at any page width.
    for (const width of [1366, 1000, 760, 420]) {
      await setWidth(page, width);
      const clashes = await page.eval(LABEL_CLASHES("#figure3 svg"));
      check(clashes.length === 0, `Figure 3 labels at ${width} px: ${clashes.slice(0, 6).join("; ")}`);
    }
    await setWidth(page, 1366);
    // One precision per column of the results table.
    const decimals = await oneDecimalsPerColumn(page, "#results-table", ["Return \u2212 random"]);
    const seedDecimals = await oneDecimalsPerColumn(page, "#seed-table", ["return \u2212 random", "return", "random"]);
    log("figure 3 labels clear at 4 widths; table decimals", JSON.stringify(decimals), "per-seed table", JSON.stringify(seedDecimals));
    await shot(page, "results");
    await shot(page, "results-robustness", ".chart.robustness");
    await shot(page, "results-figure", "#figure3 .chart");
    const done = new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error("the CSV download did not finish")), 20000);
      const off = chromium.browser.on((msg) => {
        if (msg.method === "Browser.downloadProgress" && msg.params.state === "completed") { clearTimeout(timer); off(); resolve(); }
        if (msg.method === "Browser.downloadProgress" && msg.params.state === "canceled") { clearTimeout(timer); off(); reject(new Error("download canceled")); }
      });
    });
    await page.click("#csv-download");
    await done;
    const files = readdirSync(downloads).filter((f) => f.endsWith(".csv") && !seen.has(f));
    check(files.length === 1, `downloads: ${readdirSync(downloads)}`);
    seen.add(files[0]);
    const lines = readFileSync(join(downloads, files[0]), "utf8").trim().split(/\r?\n/);
    const header = lines[0].split(",");
    for (const col of ["environment", "regime", "representation", "train_modality", "test_modality", "mean", "ci_low", "ci_high"])
      check(header.includes(col), `CSV header lacks ${col}: ${lines[0]}`);
    check(lines.length - 1 === tableRows + robustRows, `CSV has ${lines.length - 1} rows, the table ${tableRows} + ${robustRows}`);
    const levelled = lines.slice(1).filter((l) => l.split(",")[header.indexOf("level")] !== "").length;
    check(header.includes("level") && levelled === robustRows, `CSV level column: ${levelled} rows with a level, ${robustRows} failing-sensor rows`);
    for (const line of lines.slice(1)) {
      const cells = line.split(",");
      check(cells.length === header.length, `CSV row width: ${line}`);
      const mean = Number(cells[header.indexOf("mean")]), lo = Number(cells[header.indexOf("ci_low")]), hi = Number(cells[header.indexOf("ci_high")]);
      check(Number.isFinite(mean) && lo <= mean + 1e-6 && mean <= hi + 1e-6, `CI does not bracket the mean: ${line}`);
    }
    log("CSV:", files[0], lines.length - 1, "rows");

    // 4b. Every number exported: per-seed rows, bars as JSON, Figure 3 as SVG and PNG.
    const seedsCsv = await download(`#seeds-csv-download`, ".csv", "-seeds.csv");
    const seedLines = seedsCsv.trim().split(/\r?\n/);
    const seedsJson = JSON.parse(await download(`#seeds-json-download`, ".json"));
    check(seedLines.length - 1 === seedsJson.rows.length && seedsJson.rows.length > tableRows,
          `per-seed rows: CSV ${seedLines.length - 1}, JSON ${seedsJson.rows.length}, bars ${tableRows}`);
    check(seedLines[0].startsWith("environment,regime,representation") && seedLines[0].includes("seed"), `seed CSV header ${seedLines[0]}`);
    const barsJson = JSON.parse(await download(`#json-download`, ".json"));
    check(barsJson.rows.length === tableRows, `bars JSON ${barsJson.rows.length} rows`);
    const figSvg = await download(`#figure3 .chart-tools [data-download=svg]`, ".svg");
    check(figSvg.includes("<svg") && (figSvg.match(/class="bar"/g) || []).length === bars, `Figure 3 SVG: ${figSvg.slice(0, 200)}`);
    const figPng = await download(`#figure3 .chart-tools [data-download=png]`, ".png", null, true);
    checkPng(figPng, "Figure 3");
    log("exports: per-seed", seedsJson.rows.length, "rows; Figure 3 SVG", figSvg.length, "bytes, PNG", figPng.width, "x", figPng.height);

    // 5. A live episode: start, see a frame, step, play to a few frames.
    await page.eval(`location.hash = "#/episode"; true`);
    await page.waitFor(`document.querySelector("#episode-policy option")`, { what: "a trained policy to pick" });
    // A GW policy trained on one modality, acting from the other: zero-shot transfer.
    await page.eval(`(() => { const s = document.querySelector("#episode-policy");
      const o = [...s.options].find((x) => x.dataset.representation === ${JSON.stringify(TINY_EXPERIMENT.episodePolicy.representation)} &&
                                           x.dataset.train === ${JSON.stringify(TINY_EXPERIMENT.episodePolicy.train)});
      if (!o) throw new Error("no such policy to pick");
      s.value = o.value; s.dispatchEvent(new Event("change"));
      document.querySelector("#episode-modality").value = ${JSON.stringify(TINY_EXPERIMENT.episodeModality)}; return true; })()`);
    await page.click("#episode-start");
    await page.waitFor(`(() => { const i = document.querySelector("#episode-image"); return i && i.src.startsWith("data:image/png") && i.complete && i.naturalWidth > 0; })()`,
                       { what: "the first episode frame" });
    await page.waitFor(`(() => { const i = document.querySelector("#episode-reconstruction"); return i && i.complete && i.naturalWidth > 0; })()`,
                       { what: "the GW reconstruction beside the frame" });
    await page.click("#episode-step");
    await page.waitFor(`/^1\\b/.test(document.querySelector('[data-fact="step"]').textContent)`, { what: "step 1" });
    await page.click("#episode-play");
    await page.waitFor(`parseInt(document.querySelector('[data-fact="step"]').textContent) >= 4`, { what: "frames streaming" });
    await shot(page, "episode");
    log("live episode at step", await page.eval(`document.querySelector('[data-fact="step"]').textContent`));
    // 5b. Sensor controls: pause, cut the camera (the policy acting from images now reads the
    // attributes and the reconstruction shows the image the GW imagines from them), step,
    // restore; the timeline marks both changes.
    await page.click("#episode-play");
    await page.eval(`document.querySelector("#sensor-camera-cut").checked = true; true`);
    await page.click("#sensor-apply");
    await page.waitFor(`/the attributes/.test(document.querySelector("#sensor-reading").textContent)`, { what: "the policy reading the attributes" });
    const caption = await page.eval(`document.querySelector("#episode-recon-caption").textContent`);
    check(/camera cut/.test(caption), `reconstruction caption with the camera cut: ${caption}`);
    await page.waitFor(`(() => { const i = document.querySelector("#episode-reconstruction"); return i && i.complete && i.naturalWidth > 0; })()`,
                       { what: "the reconstruction from the remaining sensor" });
    const before = parseInt(await page.eval(`document.querySelector('[data-fact="step"]').textContent`));
    await page.click("#episode-step");
    await page.waitFor(`parseInt(document.querySelector('[data-fact="step"]').textContent) === ${before + 1}`, { what: "a step with the camera cut" });
    await shot(page, "episode-camera-cut");
    await page.click("#sensor-restore");
    await page.waitFor(`/the image/.test(document.querySelector("#sensor-reading").textContent)`, { what: "the policy reading the image again" });
    const marks = await page.eval(`[...document.querySelectorAll("#episode-timeline line.input-change")].map((l) => l.dataset.step)`);
    check(marks.length === 2 && Number(marks[0]) === before && Number(marks[1]) === before + 1, `timeline marks at ${marks}, expected ${before}, ${before + 1}`);
    log("sensor changes marked at steps", marks.join(", "));

    // 6. Curves: the policy seeds of each setting together, mean and band; smoothing in steps.
    await page.eval(`location.hash = "#/curves?experiments=${id}"; true`);
    const curveLabels = await page.waitFor(`(() => { const s = [...document.querySelectorAll("#curves-chart svg g.series")];
        return s.length ? s.map((g) => g.dataset.series) : null; })()`, { what: "the grouped curves" });
    const settings = TINY_EXPERIMENT.policySettings;
    check(curveLabels.length === settings && curveLabels.every((l) => l.includes(`(${TINY_EXPERIMENT.numbers.seeds} seeds)`)),
          `curves: ${curveLabels.join("; ")}`);
    const bands = await page.eval(`document.querySelectorAll("#curves-chart svg path.band").length`);
    check(bands === settings, `${bands} bands for ${settings} settings`);
    const rawPath = await page.eval(`document.querySelector("#curves-chart svg path.line").getAttribute("d")`);
    await page.eval(`(() => { const w = document.querySelector("#curves-window"); w.value = "20000"; w.dispatchEvent(new Event("change")); return true; })()`);
    await page.waitFor(`document.querySelector("#curves-chart svg path.line").getAttribute("d") !== ${JSON.stringify(rawPath)}`, { what: "the smoothed curve" });
    await page.eval(`(() => { const g = document.querySelector("#curves-group"); g.value = "stage"; g.dispatchEvent(new Event("change")); return true; })()`);
    const alone = await page.waitFor(`(() => { const n = document.querySelectorAll("#curves-chart svg g.series").length; return n > ${settings} ? n : 0; })()`,
                                     { what: "one curve per stage" });
    check(alone === settings * TINY_EXPERIMENT.numbers.seeds, `${alone} stage curves`);
    const curvesPng = await download("#curves-png", ".png", null, true);
    checkPng(curvesPng, "curves");
    const curveRows = JSON.parse(await download("#curves-data-json", ".json"));
    check(curveRows.length > 0 && "mean" in curveRows[0], "curves data JSON");
    const curveClashes = await page.eval(LABEL_CLASHES("#curves-chart svg"));
    check(curveClashes.length === 0, `curve labels: ${curveClashes.slice(0, 4).join("; ")}`);
    await shot(page, "curves");
    log("curves:", settings, "settings with bands,", alone, "stages alone");

    // 7. Latent traversals: a GW's three spaces decoded; a slider move redraws within frames.
    const gwStage = await page.eval(`fetch("/api/experiments/${id}/stages").then((r) => r.json())
        .then((j) => j.stages.find((s) => s.kind === "gw").id)`);
    await page.eval(`location.hash = "#/latents/${id}/${gwStage}"; true`);
    await page.waitFor(`(() => { const p = [...document.querySelectorAll(".latent-space")];
        return p.length === 3 && p.every((x) => +x.querySelector(".decoded").dataset.decoded >= 1 && x.querySelector("img.image").naturalWidth > 0); })()`,
        { what: "the three latent spaces decoded" });
    const spaces = await page.eval(`[...document.querySelectorAll(".latent-space")].map((p) => p.dataset.space + ":" + p.querySelectorAll("input[type=range]").length)`);
    check(spaces.some((x) => x.startsWith("gw:")) && spaces.some((x) => x.startsWith("attr:")) && spaces.some((x) => x.startsWith("vae:")), `spaces ${spaces}`);
    // Moves the first slider of a space to its far end: [ms to the new picture, whether the
    // picture changed, whether the decoded attributes beside it changed].
    const moveSlider = (space) => page.eval(`new Promise((resolve) => {
        const panel = document.querySelector('.latent-space[data-space="${space}"]');
        const before = +panel.querySelector(".decoded").dataset.decoded, src = panel.querySelector("img.image").src;
        const values = () => { const t = panel.querySelector(".attrs table"); return t ? t.textContent : null; };
        const attrs = values();
        const input = panel.querySelector("input[type=range]");
        input.value = String(input.value > 0 ? input.min : input.max);
        const t0 = performance.now();
        input.dispatchEvent(new Event("input"));
        const poll = () => { if (+panel.querySelector(".decoded").dataset.decoded > before) resolve([performance.now() - t0, panel.querySelector("img.image").src !== src, values() !== attrs]); else setTimeout(poll, 5); };
        poll(); })`);
    // The slider latency is recorded, never asserted (timings belong in gwrl bench).
    const latencies = [];
    for (const space of ["gw", "attr", "vae"]) {
      const ms = await moveSlider(space);
      check(ms[1], `moving a ${space} slider changed no picture`);
      latencies.push(`gw/${space} ${ms[0].toFixed(0)} ms`);
      // The image domain's latent: the image decoded and the attributes the GW reads from it.
      if (space === "vae") check(ms[2], "moving a GW's vae slider changed none of the attributes the GW reads from the image");
    }
    for (const space of ["gw", "vae"]) {
      const drawn = await page.eval(`(() => { const i = document.querySelector("#decoded-${space}-attr"); return i && i.complete && i.naturalWidth > 0; })()`);
      check(drawn, `the ${space} space's attributes drawn beside its image`);
    }
    const itemBefore = await page.eval(`document.querySelector("#latent-item").value`);
    await page.click("#latent-random");
    await page.waitFor(`document.querySelector("#latent-item").value !== ${JSON.stringify(itemBefore)} && document.querySelector("#latent-original").complete`,
                       { what: "a random item" });
    await shot(page, "latents");
    await page.eval(`location.hash = "#/latents/${id}/${vaeStage}"; true`);
    await page.waitFor(`(() => { const p = [...document.querySelectorAll(".latent-space")]; return p.length === 1 && +p[0].querySelector(".decoded").dataset.decoded >= 1; })()`,
                       { what: "the VAE's latent decoded" });
    // The AVAE: its latent (image and attributes decoded from it) and the attribute vector
    // (the image it imagines from them).
    const avaeStage = await page.eval(`fetch("/api/experiments/${id}/stages").then((r) => r.json())
        .then((j) => j.stages.find((s) => s.kind === "avae").id)`);
    await page.eval(`location.hash = "#/latents/${id}/${avaeStage}"; true`);
    await page.waitFor(`(() => { const p = [...document.querySelectorAll(".latent-space")];
        return p.length === 2 && p.map((x) => x.dataset.space).join() === "avae,attr" &&
               p.every((x) => +x.querySelector(".decoded").dataset.decoded >= 1 && x.querySelector("img.image").naturalWidth > 0); })()`,
        { what: "the AVAE's two spaces decoded" });
    for (const space of ["avae", "attr"]) {
      const ms = await moveSlider(space);
      check(ms[1] && ms[2], `moving an AVAE ${space} slider: picture changed ${ms[1]}, attributes changed ${ms[2]}`);
      latencies.push(`avae/${space} ${ms[0].toFixed(0)} ms`);
    }
    const avaeAttr = await page.eval(`(() => { const i = document.querySelector("#decoded-avae-attr"); return i && i.complete && i.naturalWidth > 0; })()`);
    check(avaeAttr, "the attributes decoded from the AVAE latent drawn beside its image");
    await shot(page, "latents-avae");
    log("latents: slider -> new picture in", latencies.join(", "));

    // 8. Compare: a second experiment, the same but for the evaluation episodes (so its
    // models and policies come from the cache), side by side with the first.
    // Launched from the form, which now times it from what this store measured.
    await page.eval(`location.hash = "#/launch"; true`);
    await page.waitFor(`document.querySelector("#launch-form input[type=number]")`, { what: "the launch form" });
    await page.eval(`document.querySelector("#preset").value = ${JSON.stringify(TINY_EXPERIMENT.preset)};
                     document.querySelector("#preset").dispatchEvent(new Event("change")); true`);
    await fillLaunchForm(page, "e2e tiny bis", { ...TINY_EXPERIMENT.numbers, eval_episodes: 4 });
    const estimate = await page.waitFor(`(() => { const e = document.querySelector("#launch-estimate");
        return e && /^On this machine: about/.test(e.textContent) && e.dataset.unknown === "0" ? [Number(e.dataset.seconds), e.textContent] : null; })()`,
        { what: "the measured estimate on the launch form" });
    log("launch form estimate:", estimate[1]);
    await page.click("#launch");
    const second = await page.waitFor(`(() => { const m = location.hash.match(/^#\\/experiment\\/(.+)$/); return m && m[1] !== ${JSON.stringify(id)} ? m[1] : null; })()`,
                                      { what: "the second experiment's page" });
    const ran = await page.waitFor(`fetch("/api/experiments/${second}").then((r) => r.json()).then((e) => e.status === "done" ? e.finished_at - e.started_at : 0)`,
                                   { timeout: TINY_EXPERIMENT.timeoutMs, interval: 500, what: "the second experiment" });
    // The estimate replays the stage times this store measured in the first experiment (its
    // eval stages scaled by 4/3 for the episodes; 0 for the outputs it reuses: the dataset,
    // VAE, GWs, AVAE and every policy) over one slot per core. The run adds what no stage
    // time holds (the runner's bookkeeping of every stage, reused ones too, and the
    // experiment's start: tens of ms a stage) and whatever load came or went between the two
    // runs on this shared machine (up to a factor 3 seen). So a factor 3 either way plus 2 s
    // cannot fail by noise, while counting the reused stages at their cost (the first run's
    // AVAE alone takes seconds), or milliseconds for seconds, falls outside.
    const firstStages = (await (await fetch(`${base}/api/experiments/${id}/stages`)).json()).stages;
    const longRan = firstStages.filter((s) => s.key.startsWith(TINY_EXPERIMENT.longStage)).map((s) => s.finished_at - s.started_at)[0];
    log(`second experiment: estimated ${estimate[0].toFixed(2)} s, took ${ran.toFixed(2)} s (the first's ${TINY_EXPERIMENT.longStage} took ${longRan.toFixed(1)} s)`);
    check(estimate[0] <= 3 * ran + 2 && ran <= 3 * estimate[0] + 2,
          `the launch form's estimate ${estimate[0].toFixed(2)} s against the run's ${ran.toFixed(2)} s: ${estimate[1]}`);
    await page.eval(`location.hash = "#/compare/${id}/${second}"; true`);
    const compared = await page.waitFor(`(() => { const r = document.querySelectorAll("#compare-table tbody tr"); return r.length ? r.length : 0; })()`,
                                        { what: "the comparison table" });
    check(compared === tableRows, `compare rows ${compared}, bars ${tableRows}`);
    const diffs = await page.eval(`[...document.querySelectorAll("#compare-table [data-difference]")].map((c) => c.dataset.difference)`);
    await oneDecimalsPerColumn(page, "#compare-table", ["A", "B", "B \u2212 A"]);
    check(diffs.every((d) => d !== "" && Number.isFinite(Number(d))), `differences: ${diffs}`);
    const changed = await page.eval(`[...document.querySelectorAll("#config-diff tr[data-path]")].map((r) => r.dataset.path)`);
    check(changed.includes("eval_episodes") && changed.every((p) => p === "eval_episodes" || p === "name"), `config differences: ${changed}`);
    const figs = await page.eval(`[...document.querySelectorAll("#compare-figures > div")].map((d) => d.querySelectorAll("g.bar").length)`);
    check(figs.length === 2 && figs.every((n) => n === bars), `compare figures ${figs}`);
    for (const width of [1366, 1000, 760, 420]) {
      await setWidth(page, width);
      const clashes = await page.eval(LABEL_CLASHES("#compare-figures svg"));
      check(clashes.length === 0, `compare figure labels at ${width} px: ${clashes.slice(0, 6).join("; ")}`);
    }
    await setWidth(page, 1366);
    const compareCsv = (await download("#compare-csv", ".csv")).trim().split(/\r?\n/);
    check(compareCsv.length - 1 === tableRows && compareCsv[0].includes("difference"), `compare CSV ${compareCsv[0]}`);
    await shot(page, "compare");
    log("compare:", compared, "rows,", changed.join(","), "differs");

    // 9. Curves of both experiments overlaid: each setting's seeds once per experiment, and
    // the chart as SVG, parsed, with the same series.
    await page.eval(`location.hash = "#/curves?experiments=${id},${second}"; true`);
    const both = await page.waitFor(`(() => { const s = [...document.querySelectorAll("#curves-chart svg g.series")].map((g) => g.dataset.series);
        return s.length >= ${2 * settings} ? s : null; })()`, { what: "the curves of both experiments" });
    for (const e of [id, second]) {
      const mine = both.filter((l) => l.startsWith(`#${e} `));
      check(mine.length === settings && mine.every((l) => l.includes(`(${TINY_EXPERIMENT.numbers.seeds} seeds)`)), `experiment ${e}'s curves: ${mine.join("; ")}`);
    }
    check(both.length === 2 * settings, `curves of both experiments: ${both.join("; ")}`);
    const bothSvg = await download("#curves-svg", ".svg");
    const svgSeries = await page.eval(`(() => { const d = new DOMParser().parseFromString(${JSON.stringify(bothSvg)}, "image/svg+xml");
        if (d.querySelector("parsererror") || d.documentElement.localName !== "svg") return null;
        return [...d.querySelectorAll("g.series")].map((g) => g.getAttribute("data-series")); })()`);
    check(svgSeries && JSON.stringify(svgSeries) === JSON.stringify(both), `curves SVG series: ${svgSeries}`);
    await shot(page, "curves-two-experiments");
    log("curves of both experiments:", both.length, "series; their SVG parsed,", bothSvg.length, "bytes");

    check(page.errors.length === 0, `page errors: ${page.errors.join("\n")}`);
    log("PASS");
  } finally {
    if (chromium) await chromium.close();
    server.kill("SIGTERM");
    await new Promise((r) => { if (server.exitCode !== null) r(); else { server.once("exit", r); setTimeout(() => { server.kill("SIGKILL"); r(); }, 10000); } });
    rmSync(data, { recursive: true, force: true });
    rmSync(downloads, { recursive: true, force: true });
  }
}

main().then(() => stopChildren().then(() => process.exit(0)),
            (error) => { console.error(`[e2e] FAIL: ${error.stack || error}`); stopChildren().then(() => process.exit(1)); });
