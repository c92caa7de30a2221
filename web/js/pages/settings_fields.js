// The launch form's "All settings": one field per setting of every family's table (GET
// /api/options "settings", declared once in the C++ settings tables), with its range, help
// and default per environment. A field left empty keeps the preset's value, else the
// table's default; a value given applies to every chosen environment.
import { el } from "../util.js";

const show = (v) => (Array.isArray(v) ? v.join(",") : String(v));

function defaultText(options, setting) {
  const label = (id) => (options.environments.find((e) => e.id === id) || {}).label || id;
  const first = show(setting.default);
  const others = Object.entries(setting.defaults || {})
    .filter(([, v]) => show(v) !== first)
    .map(([env, v]) => `${label(env)} ${show(v)}`);
  return `default ${first}` + (others.length ? ` (${others.join(", ")})` : "");
}

function rangeText(s) {
  if (s.list) return `comma-separated, each ${s.type === "int" ? "a whole number" : "a number"} in [${s.min}, ${s.max}]`;
  if (s.type === "choice") return s.choices.join(" | ");
  if (s.type === "bool") return "true | false";
  if (s.type === "int_list") return `sizes in [${s.min}, ${s.max}], e.g. 64,64`;
  if (s.type === "choice_list") return `some of ${s.choices.join(", ")}, comma-separated`;
  if (s.type === "string") return s.pattern_help || "text";
  if (s.type === "string_list") return `space-separated, each ${s.pattern_help || "text"}`;
  return `${s.type === "int" ? "whole number" : "number"} in [${s.min}, ${s.max}]`;
}

function inputFor(s, path, placeholder = "(preset)") {
  const attrs = { id: `setting-${path.replace(/\W/g, "-")}`, name: path, "data-field": path };
  if (s.type === "choice" || s.type === "bool") {
    const values = s.type === "bool" ? ["true", "false"] : s.choices;
    return el("select", attrs, el("option", { value: "" }, placeholder),
      values.map((v) => el("option", { value: v }, v)));
  }
  if (s.list || ["int_list", "choice_list", "string", "string_list"].includes(s.type))
    return el("input", { ...attrs, type: "text", placeholder });
  return el("input", { ...attrs, type: "number", min: s.min, max: s.max,
                       step: s.type === "int" ? 1 : "any", placeholder });
}

// The value typed for `s`, or an error message.
function valueOf(s, text) {
  if (s.type === "bool") return { value: text === "true" };
  if (s.type === "choice" || s.type === "string") return { value: text };  // the server checks
  if (s.type === "choice_list") return { value: text.split(",").map((x) => x.trim()).filter((x) => x) };
  if (s.type === "string_list") return { value: text.split(/\s+/).filter((x) => x) };
  // A list: an int_list, or a robustness grid (s.list: values of the setting's type).
  const list = s.list || s.type === "int_list";
  const numbers = (list ? text.split(",") : [text]).map((x) => Number(x.trim()));
  for (const v of numbers) {
    if (!Number.isFinite(v) || ((s.type === "int" || s.type === "int_list") && !Number.isInteger(v)))
      return { error: s.type === "number" ? "a number is needed" : "a whole number is needed" };
    if (v < s.min || v > s.max) return { error: `must be between ${s.min} and ${s.max}` };
  }
  return { value: list ? numbers : numbers[0] };
}

// One field's row: its name, input, help, range and `defaultHint`, and its message slot.
function fieldRow(s, input, path, defaultHint, errorSlot) {
  return el("label", {}, s.name, input,
    el("span", { class: "hint" }, `${s.help}; ${rangeText(s)}; ${defaultHint}`), errorSlot(path));
}

// The value typed in `input` for `s`: undefined when empty, null (with a message by the
// field at `path`) when wrong.
function typedValue(s, input, path, showError) {
  const text = input.value.trim();
  if (!text) return undefined;
  const { value, error } = valueOf(s, text);
  if (error) { showError(path, error); return null; }
  return value;
}

// `skip`: "family.name" keys the form already has a field for; `errorSlot(path)` makes the
// element a message for that field goes in.
export function settingsFields(options, skip, errorSlot) {
  const fields = [];  // {block, setting, input, path}; block: the family, or null at the top level
  const groups = [];
  for (const [family, settings] of Object.entries(options.settings || {})) {
    // The experiment table's are the form's own fields (lists, seeds, episodes), but for
    // its switches (models_per_seed), which sit at the config's top level.
    const experiment = family === "experiment";
    const rows = [];
    for (const s of settings) {
      if (s.type === "table" || skip.has(`${family}.${s.name}`)) continue;
      if (experiment && s.type !== "bool") continue;
      const block = experiment ? null : family;
      const path = block ? `config.${block}.${s.name}` : `config.${s.name}`;
      const input = inputFor(s, path);
      fields.push({ block, setting: s, input, path });
      rows.push(fieldRow(s, input, path, defaultText(options, s), errorSlot));
    }
    if (rows.length)
      groups.push(el("details", { class: "settings", "data-family": family },
        el("summary", {}, family), el("div", { class: "budgets" }, rows)));
  }
  // Adds the values typed to `config`; false (and a message by the field) if one is wrong.
  const collect = (config, showError) => {
    let ok = true;
    for (const { block, setting, input, path } of fields) {
      const value = typedValue(setting, input, path, showError);
      if (value === null) ok = false;
      else if (value !== undefined) (block ? (config[block] ||= {}) : config)[setting.name] = value;
    }
    return ok;
  };
  // A preset's own value of a field, where the form values carry it (the robustness
  // block's grids), as the field's placeholder.
  const showPreset = (presetConfig) => {
    for (const { block, setting, input } of fields) {
      const v = (block ? presetConfig[block] || {} : presetConfig)[setting.name];
      input.placeholder = v === undefined ? "(preset)" : `(preset: ${show(v)})`;
    }
  };
  return { node: el("div", { class: "all-settings" }, groups), collect, showPreset };
}

// The fields of one settings table at JSON path `path` (a nested table as a group of its
// own), for a block such as the executor's; `skip`: names the caller shows itself;
// `shown`: the values an empty field stands for (the server's default block), as
// placeholders. collect(showError) returns the object of the values typed, or null (with a
// message by each wrong field).
export function tableFields(settings, path, errorSlot, skip = [], shown = {}) {
  const parts = [];
  const rows = [], nested = [];
  for (const s of settings) {
    if (skip.includes(s.name)) continue;
    const p = `${path}.${s.name}`;
    const own = shown && typeof shown === "object" ? shown[s.name] : undefined;
    if (s.type === "table") {
      const sub = tableFields(s.settings, p, errorSlot, [], own || {});
      parts.push({ name: s.name, sub });
      nested.push(el("details", { class: "settings", "data-table": p }, el("summary", {}, s.name), sub.node));
      continue;
    }
    const input = inputFor(s, p, own === undefined ? "(default)" : `(server: ${show(own)})`);
    parts.push({ name: s.name, setting: s, input, path: p });
    const def = show(s.default);
    rows.push(fieldRow(s, input, p, `default ${def === "" ? "none" : def}`, errorSlot));
  }
  const collect = (showError) => {
    const out = {};
    let ok = true;
    for (const part of parts) {
      if (part.sub) {
        const v = part.sub.collect(showError);
        if (v === null) ok = false;
        else if (Object.keys(v).length) out[part.name] = v;
        continue;
      }
      const value = typedValue(part.setting, part.input, part.path, showError);
      if (value === null) ok = false;
      else if (value !== undefined) out[part.name] = value;
    }
    return ok ? out : null;
  };
  return { node: el("div", {}, el("div", { class: "budgets" }, rows), nested), collect };
}
