// Interactive latent traversals of a trained VAE, GW or AVAE: pick a dataset item (or a
// random one), then move one slider per latent dimension; the server decodes each change
// (at most one request in flight per space, the latest value wins) and the pictures
// update. A GW shows three spaces: its state (decoded to an image and attributes side by
// side), the attribute vector (the image the GW imagines from it) and the VAE latent of
// the image domain (the image, and the attributes the GW reads from it).
import { api, clear, el, errorBanner, formatFixed } from "../util.js";

const MODEL_KINDS = new Set(["vae", "gw", "avae"]);
const OUTPUT_CAPTION = {
  vae: "decoded by the VAE", gw: "image decoded from the GW state", attr: "the image imagined from the attributes",
  avae: "image decoded from the AVAE latent",
};

function attributeTable(names, values, id) {
  const digits = 2;
  return el("table", { class: "data compact", id, style: "width: auto" },
    el("tbody", {}, names.map((n, i) => el("tr", {}, el("td", {}, n), el("td", { class: "num" }, formatFixed(values[i], digits))))));
}

async function stagePickers(expId, stageId) {
  const experiments = (await api("/api/experiments")).experiments.sort((a, b) => (b.created_at || 0) - (a.created_at || 0));
  expId ||= (experiments.find((e) => e.status === "done") || experiments[0] || {}).id;
  const expPicker = el("select", { id: "latents-experiment", "aria-label": "experiment" },
    experiments.map((e) => el("option", { value: e.id, selected: e.id === expId || null }, `${e.name || e.id} (#${e.id})`)));
  let models = [];
  if (expId) models = (await api(`/api/experiments/${encodeURIComponent(expId)}/stages`)).stages
    .filter((s) => MODEL_KINDS.has(s.kind) && s.status === "done");
  const stagePicker = el("select", { id: "latents-stage", "aria-label": "model stage" },
    el("option", { value: "" }, models.length ? "pick a model" : "no finished model yet"),
    models.map((s) => el("option", { value: s.id, selected: s.id === stageId || null }, s.label || s.id)));
  expPicker.addEventListener("change", () => { location.hash = `#/latents/${encodeURIComponent(expPicker.value)}`; });
  stagePicker.addEventListener("change", () => {
    if (stagePicker.value) location.hash = `#/latents/${encodeURIComponent(expPicker.value)}/${encodeURIComponent(stagePicker.value)}`;
  });
  return { expId, models, node: el("div", { class: "controls" }, el("label", {}, "experiment", expPicker), el("label", {}, "model", stagePicker)) };
}

export async function latentsView(expId, stageId) {
  const pickers = await stagePickers(expId, stageId);
  const message = el("div");
  const content = el("div");
  const node = el("section", {}, el("h1", {}, "Latent traversals"), pickers.node, message, content);
  if (!stageId) {
    content.append(el("p", { class: "muted" }, "Pick a finished VAE, GW or AVAE stage: one slider per latent dimension, decoded as you move it."));
    return { node };
  }
  const base = `/api/experiments/${encodeURIComponent(pickers.expId)}/stages/${encodeURIComponent(stageId)}`;
  let info = await api(`${base}/latents?item=0`);
  const itemInput = el("input", { type: "number", id: "latent-item", min: 0, max: info.items - 1, step: 1, value: 0 });
  const latency = el("span", { class: "hint", id: "decode-latency" });
  const original = el("div");
  const spacesNode = el("div");
  // Per space: the values sent, whether a request is out, whether another change waits.
  const state = {};
  let alive = true;

  const show = (space, out) => {
    const panel = spacesNode.querySelector(`[data-space="${space}"] .decoded`);
    if (!panel) return;
    panel.querySelector("img.image").src = out.image;
    const attrs = panel.querySelector(".attrs");
    if (out.attributes && attrs) {
      clear(attrs).append(el("figure", {}, el("img", { src: out.attributes.image, alt: "attributes drawn", id: `decoded-${space}-attr` }),
                                 el("figcaption", {}, space === "attr" ? "the attributes as the environment draws them" : "the attributes decoded, drawn")),
                          attributeTable(out.attributes.names, out.attributes.values, `decoded-${space}-values`));
    }
    panel.dataset.decoded = String((+panel.dataset.decoded || 0) + 1);
  };
  const send = async (space) => {
    const s = state[space];
    s.waiting = false;
    s.busy = true;
    const t0 = performance.now();
    let delay = 0;
    try {
      const out = await api(`${base}/decode`, { method: "POST", body: { space, latent: s.values } });
      latency.textContent = `last decode ${Math.round(performance.now() - t0)} ms`;
      if (alive) show(space, out);
      clear(message);
    } catch (error) {
      if (error.status === 429) { s.waiting = true; delay = 100; }  // over the server's rate: again shortly
      else clear(message).append(errorBanner(error));
    }
    s.busy = false;
    if (s.waiting && alive) setTimeout(() => schedule(space), delay);
  };
  // At most one request per space at a time, sent on the next frame with the latest values.
  const schedule = (space) => {
    const s = state[space];
    if (s.busy) { s.waiting = true; return; }
    if (s.frame) return;
    s.frame = requestAnimationFrame(() => { s.frame = 0; send(space); });
  };

  const render = () => {
    clear(original).append(
      el("h3", {}, `Item ${info.item} of ${info.items}`),
      el("img", { class: "original", id: "latent-original", src: info.image, alt: `dataset item ${info.item}` }),
      attributeTable(info.attributes.names, info.attributes.values, "latent-item-attributes"));
    clear(spacesNode);
    for (const sp of info.spaces) {
      state[sp.name] = { values: sp.values.map((v) => Math.max(sp.min, Math.min(sp.max, v))), busy: false, waiting: false, frame: 0 };
      const step = (sp.max - sp.min) / 400;
      const sliders = sp.values.map((v, i) => {
        const name = sp.names ? sp.names[i] : `z${i}`;
        const out = el("output", {}, formatFixed(state[sp.name].values[i], 2));
        const input = el("input", { type: "range", min: sp.min, max: sp.max, step, value: state[sp.name].values[i],
                                    "data-dim": i, "aria-label": `${sp.label} ${name}` });
        input.addEventListener("input", () => {
          state[sp.name].values[i] = Number(input.value);
          out.textContent = formatFixed(Number(input.value), 2);
          schedule(sp.name);
        });
        return el("label", {}, el("span", {}, name), input, out);
      });
      const reset = el("button", { class: "secondary small", type: "button", onclick: () => render() }, "reset to the item");
      spacesNode.append(el("div", { class: "panel latent-space", "data-space": sp.name },
        el("div", { class: "row" }, el("h3", {}, `${sp.label} (${sp.dim} dimensions)`), el("span", { class: "spacer" }), reset),
        el("div", { class: "decoded", "data-decoded": "0" },
           el("figure", {}, el("img", { class: "image", id: `decoded-${sp.name}`, alt: OUTPUT_CAPTION[sp.name] }),
              el("figcaption", {}, OUTPUT_CAPTION[sp.name])),
           el("div", { class: "attrs row" })),
        el("div", { class: "sliders" }, sliders)));
      schedule(sp.name);
    }
  };
  const loadItem = async (item) => {
    try {
      info = await api(`${base}/latents?item=${item}`);
      itemInput.value = info.item;
      render();
      clear(message);
    } catch (error) { clear(message).append(errorBanner(error)); }
  };
  itemInput.addEventListener("change", () => loadItem(Math.max(0, Math.min(info.items - 1, Math.round(Number(itemInput.value) || 0)))));
  const random = el("button", { class: "secondary", type: "button", id: "latent-random",
                                onclick: () => loadItem(Math.floor(Math.random() * info.items)) }, "Random item");
  content.append(el("p", { class: "muted" }, `${info.kind.toUpperCase()} of ${info.environment}: move a slider and the server decodes the point.`),
                 el("div", { class: "controls" }, el("label", {}, "dataset item", itemInput), random, latency),
                 el("div", { class: "latents" }, original, spacesNode));
  render();
  return { node, teardown: () => { alive = false; } };
}
