// End-to-end test of the dashboard in headless Chromium, against the real gwrl binary:
// starts `gwrl serve` on a free port with a temporary data directory, launches a tiny
// experiment from the form, waits for its progress to reach done, checks the Figure 3
// bar chart, plays a live episode frame and downloads the results CSV.
// usage: node --experimental-websocket dashboard_test.mjs path/to/gwrl [screenshot-dir]
import { spawn } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { launchChromium, Page } from "./cdp.mjs";
import { TINY_EXPERIMENT } from "./tiny_experiment.mjs";

const [binary, shotDir] = process.argv.slice(2);
if (!binary) { console.error("usage: dashboard_test.mjs GWRL_BINARY [SCREENSHOT_DIR]"); process.exit(2); }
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

async function main() {
  const data = mkdtempSync(join(tmpdir(), "gwrl-e2e-data-"));
  const port = await freePort();
  const server = spawn(binary, ["serve", "--host", "127.0.0.1", "--port", String(port), "--data", data, "--jobs", "2"],
                       { stdio: ["ignore", "pipe", "pipe"] });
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
    const downloads = mkdtempSync(join(tmpdir(), "gwrl-e2e-downloads-"));
    await chromium.browser.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: downloads, eventsEnabled: true });
    const page = await Page.open(chromium.browser, `${base}/#/launch`);

    // 1. Launch a tiny experiment from the form.
    await page.waitFor(`document.querySelector("#launch-form input[type=number]")`, { what: "the launch form" });
    await page.eval(`document.querySelector("#preset").value = ${JSON.stringify(TINY_EXPERIMENT.preset)};
                     document.querySelector("#preset").dispatchEvent(new Event("change")); true`);
    // A bad value first: the form must say what is wrong next to the field.
    await page.eval(`(() => { const i = document.querySelector('[data-field="config.${TINY_EXPERIMENT.badField}"]'); i.value = "-1"; return true; })()`);
    await page.click("#launch");
    const fieldError = await page.waitFor(`document.querySelector('[data-error-for="config.${TINY_EXPERIMENT.badField}"]').textContent`,
                                          { what: "a validation message next to the field" });
    log("validation message:", fieldError);
    await shot(page, "launch-invalid");
    await page.eval(`document.querySelector("#name").value = "e2e tiny"; true`);
    for (const [key, values] of Object.entries(TINY_EXPERIMENT.choices))
      await page.eval(`(() => { const want = ${JSON.stringify(values)};
        const boxes = [...document.querySelectorAll('input[type=checkbox][name="${key}"]')];
        if (!boxes.length) throw new Error("no choices for ${key}");
        for (const b of boxes) b.checked = want.includes(b.value); return true; })()`);
    for (const [key, value] of Object.entries(TINY_EXPERIMENT.numbers))
      await page.eval(`(() => { const i = document.querySelector('[data-field="config.${key}"]');
        if (!i) throw new Error("no field ${key}"); i.value = ${JSON.stringify(String(value))}; return true; })()`);
    await shot(page, "launch");
    await page.click("#launch");
    const id = await page.waitFor(`(location.hash.match(/^#\\/experiment\\/(.+)$/) || [])[1]`, { what: "the experiment page" });
    log("launched experiment", id);

    // 2. Watch its progress reach done on the experiment page.
    await page.waitFor(`document.querySelector("#stage-graph svg g.node")`, { what: "the stage graph" });
    await shot(page, "experiment-running");
    const status = await page.waitFor(`(() => { const b = document.querySelector("#experiment-header .badge");
        const t = b ? b.textContent : ""; return /done|failed|cancelled/.test(t) ? t : ""; })()`,
        { timeout: TINY_EXPERIMENT.timeoutMs, interval: 500, what: "the experiment to finish" });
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
    await shot(page, "experiment-vae-evaluation");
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
    const tableRows = await page.eval(`document.querySelectorAll("#results-table tbody tr").length`);
    await shot(page, "results");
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
    const files = readdirSync(downloads).filter((f) => f.endsWith(".csv"));
    check(files.length === 1, `downloads: ${readdirSync(downloads)}`);
    const lines = readFileSync(join(downloads, files[0]), "utf8").trim().split(/\r?\n/);
    const header = lines[0].split(",");
    for (const col of ["environment", "regime", "representation", "train_modality", "test_modality", "mean", "ci_low", "ci_high"])
      check(header.includes(col), `CSV header lacks ${col}: ${lines[0]}`);
    check(lines.length - 1 === tableRows, `CSV has ${lines.length - 1} rows, the table ${tableRows}`);
    for (const line of lines.slice(1)) {
      const cells = line.split(",");
      check(cells.length === header.length, `CSV row width: ${line}`);
      const mean = Number(cells[header.indexOf("mean")]), lo = Number(cells[header.indexOf("ci_low")]), hi = Number(cells[header.indexOf("ci_high")]);
      check(Number.isFinite(mean) && lo <= mean + 1e-6 && mean <= hi + 1e-6, `CI does not bracket the mean: ${line}`);
    }
    log("CSV:", files[0], lines.length - 1, "rows");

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
    check(page.errors.length === 0, `page errors: ${page.errors.join("\n")}`);
    log("PASS");
  } finally {
    if (chromium) await chromium.close();
    server.kill("SIGTERM");
    await new Promise((r) => { if (server.exitCode !== null) r(); else { server.once("exit", r); setTimeout(() => { server.kill("SIGKILL"); r(); }, 10000); } });
    rmSync(data, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (error) => { console.error(`[e2e] FAIL: ${error.stack || error}`); process.exit(1); });
