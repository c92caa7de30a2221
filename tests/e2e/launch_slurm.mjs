// The launch form's executor block in headless Chromium, against a `gwrl serve` that found
// sbatch (tests/slurm/slurm_test.py starts it beside a real one-node cluster): the form
// offers "Where stages run" with /api/options' executor fields, refuses a value out of
// range next to its field, launches the tiny experiment as Slurm jobs, and the experiment
// page lists each running stage with its Slurm job id and state.
// usage: node --experimental-websocket launch_slurm.mjs BASE_URL
// Prints one JSON line {"id", "job"} (the experiment and the job text the page showed).
import { launchChromium, Page } from "./cdp.mjs";
import { TINY_EXPERIMENT } from "./tiny_experiment.mjs";

const [base] = process.argv.slice(2);
if (!base) { console.error("usage: launch_slurm.mjs BASE_URL"); process.exit(2); }

function check(condition, message) { if (!condition) throw new Error(`check failed: ${message}`); }

// The data-field paths tableFields draws for a settings table at `path` (skip: top names
// the caller shows itself): plain fields first, then each nested table's.
function fieldPaths(settings, path, skip = []) {
  const plain = [], nested = [];
  for (const s of settings) {
    if (skip.includes(s.name)) continue;
    if (s.type === "table") nested.push(...fieldPaths(s.settings, `${path}.${s.name}`));
    else plain.push(`${path}.${s.name}`);
  }
  return [...plain, ...nested];
}

const setField = (path, value) => `(() => { const i = document.querySelector('[data-field="${path}"]');
  if (!i) throw new Error("no field ${path}"); i.value = ${JSON.stringify(String(value))};
  i.dispatchEvent(new Event("change", { bubbles: true })); return true; })()`;

async function main() {
  const chromium = await launchChromium();
  try {
    const options = await (await fetch(`${base}/api/options`)).json();
    const ex = options.executor;
    check(ex && ex.slurm === true, `/api/options does not offer slurm: ${JSON.stringify(ex && ex.slurm)}`);
    const page = await Page.open(chromium.browser, `${base}/#/launch`);
    await page.waitFor(`document.querySelector("#executor-kind")`, { what: "the form's executor choice" });
    const kind = ex.settings.find((s) => s.name === "kind");
    const choices = await page.eval(`[...document.querySelector("#executor-kind").options].map((o) => o.value)`);
    check(JSON.stringify(choices) === JSON.stringify(kind.choices), `executor choices ${choices}, table ${kind.choices}`);
    check(await page.eval(`document.querySelector("#executor-kind").value === "local" && document.querySelector("#executor-slurm").hidden`),
          "the form does not start on the server's default (local, slurm fields hidden)");
    const want = fieldPaths(ex.settings, "config.executor", ["kind"]);
    const fields = await page.eval(`[...document.querySelectorAll("#executor-slurm [data-field]")].map((n) => n.dataset.field)`);
    check(JSON.stringify(fields) === JSON.stringify(want), `slurm fields ${fields}, /api/options ${want}`);

    await page.eval(`(() => { const k = document.querySelector("#executor-kind"); k.value = "slurm";
      k.dispatchEvent(new Event("change")); return true; })()`);
    check(await page.eval(`!document.querySelector("#executor-slurm").hidden`), "slurm fields still hidden after choosing slurm");
    await page.eval(`document.querySelector("#preset").value = ${JSON.stringify(TINY_EXPERIMENT.preset)};
                     document.querySelector("#preset").dispatchEvent(new Event("change")); true`);
    await page.eval(`document.querySelector("#name").value = "e2e slurm"; true`);
    for (const [key, values] of Object.entries(TINY_EXPERIMENT.choices))
      await page.eval(`(() => { const want = ${JSON.stringify(values)};
        for (const b of document.querySelectorAll('input[type=checkbox][name="${key}"]')) b.checked = want.includes(b.value);
        return true; })()`);

    // Out of range: a message by the field, nothing launched.
    const poll = ex.settings.find((s) => s.name === "poll_seconds");
    await page.eval(setField("config.executor.poll_seconds", poll.min / 2));
    await page.click("#launch");
    const message = await page.waitFor(`(document.querySelector('[data-error-for="config.executor.poll_seconds"]') || {}).textContent`,
                                       { what: "a message next to poll_seconds" });
    const listed = await (await fetch(`${base}/api/experiments`)).json();
    check(listed.experiments.length === 0, `an experiment was stored despite the bad field: ${listed.experiments.length}`);

    await page.eval(setField("config.executor.poll_seconds", 0.5));
    await page.click("#launch");
    const id = await page.waitFor(`(location.hash.match(/^#\\/experiment\\/(.+)$/) || [])[1]`, { what: "the experiment page" });
    const job = await page.waitFor(`(document.querySelector("#running-stages .stage-job") || {}).textContent`,
                                   { what: "a running stage with its Slurm job", timeout: 120000 });
    check(/^slurm \d+(_\d+)? [A-Z]+$/.test(job), `the stage's job reads ${JSON.stringify(job)}`);
    console.log(JSON.stringify({ id: decodeURIComponent(id), job, refused: message }));
  } finally {
    await chromium.close();
  }
}

main().then(() => process.exit(0), (error) => { console.error(error.stack || String(error)); process.exit(1); });
