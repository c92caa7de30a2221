// Small DOM and API helpers shared by the dashboard's views.

// el("div", {class: "x", onclick: f}, child, "text", ...) -> HTMLElement.
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else if (key === "dataset") Object.assign(node.dataset, value);
    // Through CSSOM: the Content-Security-Policy (style-src 'self') refuses style="" attributes.
    else if (key === "style") node.style.cssText = value;
    else node.setAttribute(key, value === true ? "" : value);
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error : `HTTP ${status}`);
    this.status = status;
    this.field = body && body.field ? body.field : "";
  }
}

// fetch + JSON, throwing ApiError with the server's message on 4xx/5xx.
export async function api(path, options = {}) {
  const init = { method: options.method || "GET", headers: {} };
  // The server refuses a POST or DELETE that is not JSON (its guard against forged requests).
  if (init.method !== "GET") init.headers["Content-Type"] = "application/json";
  if (options.body !== undefined) init.body = JSON.stringify(options.body);
  const response = await fetch(path, init);
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = { error: text }; }
  if (!response.ok) throw new ApiError(response.status, body);
  return body;
}

export const STATUS_SYMBOL = { queued: "\u25CB", pending: "\u25CB", running: "\u25B6", done: "\u2713",
                               failed: "\u2717", cancelled: "\u25A0", blocked: "\u2298", interrupted: "\u25A0" };

// Whether an experiment or stage may still change.
export const isActive = (status) => ["pending", "queued", "running"].includes(status);

export function statusBadge(status) {
  return el("span", { class: `badge ${status}` }, `${STATUS_SYMBOL[status] || "?"} ${status}`);
}

export function progressBar(fraction, status) {
  const pct = Math.max(0, Math.min(1, fraction || 0)) * 100;
  const bar = el("div", { class: `progress ${status || ""}`, role: "progressbar",
                          "aria-valuemin": 0, "aria-valuemax": 100, "aria-valuenow": pct.toFixed(0) });
  const fill = el("span");
  fill.style.width = `${pct}%`;
  bar.append(fill, el("em", {}, `${pct.toFixed(0)}%`));
  return bar;
}

// Seconds since the epoch -> "2026-12-12 23:04".
export function formatTime(seconds) {
  if (!seconds) return "\u2013";
  const d = new Date(seconds * 1000);
  const pad = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
}

export function formatDuration(seconds) {
  if (seconds === null || seconds === undefined || !isFinite(seconds)) return "\u2013";
  seconds = Math.max(0, Math.round(seconds));
  const h = Math.floor(seconds / 3600), m = Math.floor((seconds % 3600) / 60), s = seconds % 60;
  if (h) return `${h} h ${String(m).padStart(2, "0")} min`;
  if (m) return `${m} min ${String(s).padStart(2, "0")} s`;
  return `${s} s`;
}

// Duration of an experiment or stage: until now while it runs.
export function elapsed(item) {
  if (!item.started_at) return null;
  const end = item.finished_at || Date.now() / 1000;
  return end - item.started_at;
}

export function formatNumber(x, digits = 3) {
  if (x === null || x === undefined || Number.isNaN(x)) return "\u2013";
  const a = Math.abs(x);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return x.toExponential(2);
  return Number(x.toPrecision(digits + 1)).toString();
}

// The decimals that give the largest of `values` `significant` digits, so that every number
// of one table column (or row) is written with the same precision.
export function decimalsFor(values, significant = 3) {
  const big = Math.max(0, ...values.filter(Number.isFinite).map(Math.abs));
  if (!big) return 0;
  return Math.max(0, Math.min(6, significant - 1 - Math.floor(Math.log10(big))));
}

export function formatFixed(x, decimals) {
  if (typeof x !== "number" || !Number.isFinite(x)) return "\u2013";
  return x.toFixed(decimals);
}

export function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); return node; }

export function errorBanner(error) {
  return el("div", { class: "banner error", role: "alert" }, String(error.message || error));
}

// Saves `blob` as a file named `filename` (through a temporary link; the page's
// Content-Security-Policy allows it, as a download is not a fetch).
export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = el("a", { href: url, download: filename, class: "hidden-download" });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30000);
}

export function saveJson(data, filename) {
  saveBlob(new Blob([JSON.stringify(data, null, 1)], { type: "application/json" }), filename);
}

// Rows of flat objects -> CSV text with `columns` as header.
export function toCsv(rows, columns) {
  const cell = (v) => {
    if (v === null || v === undefined) return "";
    const s = String(v);
    return /[",\n\r]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
  };
  return [columns.join(","), ...rows.map((r) => columns.map((c) => cell(r[c])).join(","))].join("\n") + "\n";
}

// "≈ 12 min" for an estimate of the time left: {seconds, unknown_stages, queue_bound} or a
// number; "≥" where it is a floor (stages never timed here, or a batch queue's waits).
export function formatTimeLeft(left, sinceMs = 0) {
  if (left === null || left === undefined) return "\u2013";
  const seconds = typeof left === "number" ? left : left.seconds;
  if (seconds === null || seconds === undefined) return "unknown";
  const rest = Math.max(0, seconds - sinceMs / 1000);
  const floor = typeof left === "object" && (left.unknown_stages > 0 || left.queue_bound);
  return `${floor ? "\u2265 " : "\u2248 "}${formatDuration(rest)}`;
}
