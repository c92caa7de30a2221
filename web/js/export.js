// Download buttons: a chart as SVG or PNG, a table as CSV or JSON (docs/api.md has the
// server-side exports; these save exactly what the page shows).
import { el, saveBlob, saveJson, toCsv } from "./util.js";
import { pngBlob, svgBlob } from "./charts.js";

// "SVG" and "PNG" buttons for the chart `getNode()` returns, saved as basename.svg/.png.
export function chartDownloads(getNode, basename, idPrefix = null) {
  const button = (label, make, ext) => el("button", {
    class: "secondary small", type: "button", "data-download": ext, id: idPrefix ? `${idPrefix}-${ext}` : null,
    title: `save as ${label}`,
    onclick: async () => { const node = getNode(); if (node) saveBlob(await make(node), `${basename}.${ext}`); },
  }, label);
  return el("span", { class: "downloads" }, button("SVG", (n) => svgBlob(n), "svg"), button("PNG", (n) => pngBlob(n, 2), "png"));
}

// "CSV" and "JSON" buttons for rows of flat objects.
export function tableDownloads(getRows, columns, basename, idPrefix = null) {
  const id = (ext) => (idPrefix ? `${idPrefix}-${ext}` : null);
  return el("span", { class: "downloads" },
    el("button", { class: "secondary small", type: "button", id: id("csv"), "data-download": "csv",
                   onclick: () => saveBlob(new Blob([toCsv(getRows(), columns)], { type: "text/csv" }), `${basename}.csv`) }, "CSV"),
    el("button", { class: "secondary small", type: "button", id: id("json"), "data-download": "json",
                   onclick: () => saveJson(getRows(), `${basename}.json`) }, "JSON"));
}
