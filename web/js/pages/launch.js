// The launch form, built from /api/options: a preset, then the environments, regimes,
// representations, algorithms, seeds and step budgets it sets (all editable), every
// other setting of the tables (settings_fields.js), and, when the server found sbatch,
// where the stages run (local or slurm, with the executor table's fields). Messages
// appear next to the field they are about, from the checks here or from the server's
// validation (its error names the field path, e.g. "config.seeds").
import { api, clear, el, errorBanner, formatDuration } from "../util.js";
import { settingsFields, tableFields } from "./settings_fields.js";

const idOf = (v) => (typeof v === "object" ? v.id : v);
const labelOf = (v) => (typeof v === "object" ? v.label || v.id : v);

function getPath(obj, path) {
  return path.split(".").reduce((o, k) => (o && typeof o === "object" ? o[k] : undefined), obj);
}
function setPath(obj, path, value) {
  const keys = path.split(".");
  let o = obj;
  for (const k of keys.slice(0, -1)) o = o[k] ||= {};
  o[keys[keys.length - 1]] = value;
}

export async function launchView() {
  const options = await api("/api/options");
  const banner = el("div");
  const form = el("form", { class: "launch panel", id: "launch-form", novalidate: true });
  const errors = new Map();  // field path -> message element
  const errorSlot = (path) => {
    const slot = el("div", { class: "error", id: `error-${path.replace(/\W/g, "-")}`, "data-error-for": path, role: "alert" });
    errors.set(path, slot);
    return slot;
  };

  const presetSelect = el("select", { id: "preset", name: "preset", "data-field": "preset" },
    options.presets.map((p) => el("option", { value: p.name }, p.name)));
  const presetHint = el("div", { class: "hint" });
  const estimate = el("div", { class: "hint", id: "launch-estimate", "aria-live": "polite" });
  const nameInput = el("input", { type: "text", id: "name", name: "name", "data-field": "name", placeholder: "optional", maxlength: 80 });
  form.append(el("label", { for: "name" }, "Name"), el("div", { class: "field" }, nameInput, errorSlot("name")));
  form.append(el("label", { for: "preset" }, "Preset"), el("div", { class: "field" }, presetSelect, presetHint, estimate, errorSlot("preset")));

  const choiceInputs = new Map();  // key -> [checkbox]
  for (const choice of options.choices) {
    const path = `config.${choice.key}`;
    const boxes = choice.values.map((v) => el("input", { type: "checkbox", name: choice.key, value: idOf(v), "data-field": path }));
    choiceInputs.set(choice.key, boxes);
    form.append(el("div", { class: "label", id: `label-${choice.key}` }, choice.label),
      el("div", { class: "field", role: "group", "aria-labelledby": `label-${choice.key}` },
         el("div", { class: "choices" }, boxes.map((box, i) => el("label", {}, box, " ", labelOf(choice.values[i])))),
         choice.hint ? el("div", { class: "hint" }, choice.hint) : null,
         errorSlot(path)));
  }
  const numberInputs = new Map();
  const budgets = el("div", { class: "budgets" });
  for (const number of options.numbers) {
    const path = `config.${number.key}`;
    const input = el("input", { type: "number", id: `number-${number.key.replace(/\W/g, "-")}`, name: number.key, "data-field": path,
                                min: number.min, max: number.max, step: 1, required: true });
    numberInputs.set(number.key, input);
    budgets.append(el("label", {}, number.label, input, number.hint ? el("span", { class: "hint" }, number.hint) : null, errorSlot(path)));
  }
  form.append(el("div", { class: "label" }, "Seeds and step budgets"), el("div", { class: "field" }, budgets));
  const all = settingsFields(options, new Set(options.numbers.map((n) => n.key)), errorSlot);
  form.append(el("div", { class: "label" }, "All settings"),
    el("div", { class: "field" }, all.node,
       el("div", { class: "hint" }, "Empty: the preset's value. A value given applies to every chosen environment.")));
  // Where the stages run: offered only when the server found sbatch (/api/options
  // "executor"); local runs them on the server's cores, slurm as one batch job each, with
  // the executor table's settings (empty: the server's default block, else the table's).
  let executor = null;
  if (options.executor && options.executor.slurm) {
    const ex = options.executor;
    const kind = ex.settings.find((x) => x.name === "kind");
    const kindSelect = el("select", { id: "executor-kind", name: "executor.kind", "data-field": "config.executor.kind" },
      kind.choices.map((c) => el("option", { value: c }, c)));
    kindSelect.value = (ex.default && ex.default.kind) || "local";
    const fields = tableFields(ex.settings, "config.executor", errorSlot, ["kind"],
                               ex.default && ex.default.kind === "slurm" ? ex.default : {});
    const slurmBlock = el("div", { class: "executor-slurm", id: "executor-slurm" }, fields.node);
    const sync = () => { slurmBlock.hidden = kindSelect.value !== "slurm"; };
    kindSelect.addEventListener("change", sync);
    sync();
    form.append(el("label", { for: "executor-kind" }, "Where stages run"),
      el("div", { class: "field" }, kindSelect,
         el("div", { class: "hint" }, "local: on this server's cores; slurm: each stage a batch job (sbatch found on this server; docs/cluster.md)"),
         errorSlot("config.executor.kind"), slurmBlock));
    executor = { kindSelect, fields };
  }
  const submit = el("button", { type: "submit", id: "launch" }, "Launch");
  form.append(el("span"), el("div", { class: "row" }, submit, el("span", { class: "hint" }, "The job runner starts it as soon as a slot is free.")));

  const applyPreset = () => {
    const preset = options.presets.find((p) => p.name === presetSelect.value);
    if (!preset) return;
    presetHint.textContent = preset.description || "";
    for (const [key, boxes] of choiceInputs) {
      const chosen = (getPath(preset.config, key) || []).map(String);
      for (const box of boxes) box.checked = chosen.includes(box.value);
    }
    for (const [key, input] of numberInputs) {
      const v = getPath(preset.config, key);
      input.value = v === undefined ? "" : v;
    }
    all.showPreset(preset.config);
    clearErrors();
    updateEstimate();
  };
  const clearErrors = () => {
    for (const slot of errors.values()) slot.textContent = "";
    for (const n of form.querySelectorAll(".invalid")) n.classList.remove("invalid");
    clear(banner);
  };
  const reportError = (field, message) => {
    // The closest field we have a slot for: "config.seeds[0]" -> "config.seeds".
    let path = field || "";
    // (an index first, then a name; a path with neither left ends the search)
    while (path && !errors.has(path)) {
      const up = path.replace(/\[[^\]]*\]$|\.[^.[]*$/, "");
      path = up === path ? "" : up;
    }
    if (path && errors.has(path)) {
      errors.get(path).textContent = message;
      for (const n of form.querySelectorAll(`[data-field="${path}"]`)) n.classList.add("invalid");
      errors.get(path).scrollIntoView({ block: "nearest" });
    } else {
      banner.append(el("div", { class: "banner error", role: "alert" }, message));
    }
  };
  // The time this config takes here: its stages replayed on the runner's slots with the
  // times this data directory measured for stages like them (server side: /api/estimate).
  let estimateTimer = null, estimateSeq = 0;
  const updateEstimate = () => {
    clearTimeout(estimateTimer);
    estimateTimer = setTimeout(async () => {
      const config = collect(true);
      const mine = ++estimateSeq;
      if (!config) { estimate.textContent = ""; return; }
      try {
        const e = await api("/api/estimate", { method: "POST", body: { preset: presetSelect.value, config } });
        if (mine !== estimateSeq) return;
        const timed = e.stages - e.unknown_stages;
        estimate.dataset.seconds = e.seconds;
        estimate.dataset.unknown = e.unknown_stages;
        estimate.textContent = !timed
          ? `No stage like these has run in this data directory yet, so there is no measured estimate (${e.stages} stages).`
          : `${e.queue_bound ? "On the cluster" : "On this machine"}: ${e.unknown_stages || e.queue_bound ? "at least " : "about "}${formatDuration(e.seconds)} for ${e.stages} stages ` +
            `${e.queue_bound ? "if the batch queue runs every ready one at once (its waits come on top)" : `at ${e.concurrency} at a time`}` +
            `${e.reused ? `, ${e.reused} already done (reused)` : ""}, from the ${e.timed_stages} stage runs timed here` +
            `${e.unknown_stages ? `; ${e.unknown_stages} stages of kinds never timed here count as 0` : ""}.`;
      } catch (error) {
        if (mine === estimateSeq) estimate.textContent = "";
      }
    }, 250);
  };
  form.addEventListener("change", updateEstimate);
  form.addEventListener("input", updateEstimate);
  presetSelect.addEventListener("change", applyPreset);
  if (options.presets.length) presetSelect.value = (options.presets.find((p) => p.name === "quick") || options.presets[0]).name;
  applyPreset();

  const collect = (quiet = false) => {
    const config = {};
    let ok = true;
    const showError = quiet ? () => {} : reportError;
    for (const choice of options.choices) {
      const chosen = choiceInputs.get(choice.key).filter((b) => b.checked).map((b) => b.value);
      if (chosen.length < (choice.min ?? 1)) { showError(`config.${choice.key}`, `choose at least ${choice.min ?? 1}`); ok = false; }
      setPath(config, choice.key, chosen);
    }
    for (const number of options.numbers) {
      const input = numberInputs.get(number.key), text = input.value.trim(), v = Number(text);
      if (!text || !Number.isInteger(v)) { showError(`config.${number.key}`, "a whole number is needed"); ok = false; continue; }
      if ((number.min !== undefined && v < number.min) || (number.max !== undefined && v > number.max)) {
        showError(`config.${number.key}`, `must be between ${number.min} and ${number.max}`); ok = false; continue;
      }
      setPath(config, number.key, v);
    }
    if (!all.collect(config, showError)) ok = false;
    if (executor) {
      const block = executor.fields.collect(showError);
      if (block === null) ok = false;
      else config.executor = executor.kindSelect.value === "slurm" ? { kind: "slurm", ...block } : { kind: "local" };
    }
    return ok ? config : null;
  };

  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    clearErrors();
    const config = collect();
    if (!config) return;
    const request = { preset: presetSelect.value, config };
    if (nameInput.value.trim()) request.name = nameInput.value.trim();
    submit.disabled = true;
    try {
      const created = await api("/api/experiments", { method: "POST", body: request });
      location.hash = `#/experiment/${encodeURIComponent(created.id)}`;
    } catch (error) {
      if (error.status && error.status < 500) reportError(error.field, error.message);
      else banner.append(errorBanner(error));
    } finally {
      submit.disabled = false;
    }
  });

  const node = el("section", {}, el("h1", {}, "Launch an experiment"), banner, form);
  return { node };
}
