// Live episode: a trained policy plays one episode, acting from the modality chosen
// here (possibly not the one it was trained on: zero-shot transfer). Each frame shows
// the observation image, reward, action and attributes, and beside the image what the
// GW reconstructs from the other modality. Play streams frames by server-sent events;
// pausing closes the stream, Step asks for one frame.
import { api, clear, el, errorBanner, formatNumber } from "../util.js";

const MODALITIES = [["attr", "attributes (attr)"], ["v", "image (v)"]];

export async function episodeView(experimentId) {
  const policies = (await api(`/api/policies${experimentId ? `?experiment=${encodeURIComponent(experimentId)}` : ""}`)).policies;
  const message = el("div");
  const policySelect = el("select", { id: "episode-policy", name: "policy", style: "max-width: 26rem" },
    policies.map((p) => el("option", { value: p.id, "data-representation": p.representation, "data-train": p.train_modality }, p.label || p.id)));
  const modalitySelect = el("select", { id: "episode-modality", name: "modality" },
    MODALITIES.map(([v, label]) => el("option", { value: v }, label)));
  const seedInput = el("input", { id: "episode-seed", type: "number", min: 0, step: 1, value: 0, style: "width: 6rem" });
  const speed = el("select", { id: "episode-speed" }, [["400", "slow"], ["150", "normal"], ["30", "fast"]].map(([v, l]) =>
    el("option", { value: v, selected: v === "150" || null }, l)));
  const startButton = el("button", { id: "episode-start", type: "button" }, "Start episode");
  const playButton = el("button", { id: "episode-play", type: "button", class: "secondary", disabled: true }, "\u25B6 Play");
  const stepButton = el("button", { id: "episode-step", type: "button", class: "secondary", disabled: true }, "Step");
  const syncModality = () => {
    const p = policies.find((x) => x.id === policySelect.value);
    if (p && p.train_modality) modalitySelect.value = p.train_modality;
  };
  policySelect.addEventListener("change", syncModality);
  syncModality();

  const imageBox = el("figure", {}, el("img", { id: "episode-image", alt: "observation" }), el("figcaption", {}, "what the environment shows"));
  const reconBox = el("figure", {}, el("img", { id: "episode-reconstruction", alt: "GW reconstruction" }), el("figcaption", { id: "episode-recon-caption" }, ""));
  const facts = el("dl", { class: "kv", id: "episode-facts" });
  const attrTable = el("table", { class: "data compact", id: "episode-attributes" });
  const stateList = el("dl", { class: "kv", id: "episode-state" });
  const stage = el("div", { class: "episode", hidden: true }, imageBox, reconBox,
                   el("div", {}, facts, el("h3", {}, "Attributes (normalised, what attr policies see)"), attrTable,
                      el("h3", {}, "State"), stateList));
  const node = el("section", {}, el("h1", {}, "Live episode"), message,
    policies.length ? null : el("div", { class: "banner info" }, "No trained policies yet: run an experiment until its policy stages finish."),
    el("div", { class: "controls panel" },
       el("label", {}, "policy", policySelect), el("label", {}, "acts from", modalitySelect),
       el("label", {}, "episode seed", seedInput), startButton, playButton, stepButton, el("label", {}, "speed", speed)),
    stage);

  let episode = null, source = null, info = null;
  const stopStream = () => { if (source) { source.close(); source = null; } playButton.textContent = "\u25B6 Play"; };
  const show = (frame) => {
    stage.hidden = false;
    document.getElementById("episode-image").src = frame.image;
    const recon = frame.reconstruction || {};
    const img = document.getElementById("episode-reconstruction");
    if (recon.image) img.src = recon.image; else img.removeAttribute("src");
    document.getElementById("episode-recon-caption").textContent = recon.caption ||
      (recon.from ? `imagined by the GW from ${recon.from === "attr" ? "the attributes" : "the image"}` : "");
    const action = Array.isArray(frame.action) ? frame.action.map((a) => formatNumber(a, 3)).join(", ") : frame.action;
    const items = [["step", `${frame.step}${info && info.max_steps ? ` / ${info.max_steps}` : ""}`],
                   ["acting from", frame.modality || modalitySelect.value],
                   ["action", `${action ?? "\u2013"}${frame.action_label ? ` (${frame.action_label})` : ""}`],
                   ["reward", formatNumber(frame.reward, 4)], ["return", formatNumber(frame["return"], 5)],
                   ["state", frame.done ? (frame.terminated ? "\u2713 reached the goal" : frame.truncated ? "\u25A0 time limit" : "\u25A0 ended") : "\u25B6 running"]];
    clear(facts).append(...items.flatMap(([k, v]) => [el("dt", {}, k), el("dd", { "data-fact": k }, v)]));
    const names = (frame.attributes && frame.attributes.names) || [];
    const values = (frame.attributes && frame.attributes.values) || [];
    const recValues = recon.attributes && recon.attributes.values;
    const state = frame.state || { names: [], values: [] };
    clear(stateList).append(...state.names.flatMap((n, i) => [el("dt", {}, n), el("dd", {}, formatNumber(state.values[i], 3))]));
    if (!frame.reconstruction) document.getElementById("episode-recon-caption").textContent = "unimodal policy: no second modality to reconstruct from";
    clear(attrTable).append(el("thead", {}, el("tr", {}, el("th", {}, "attribute"), el("th", { class: "num" }, "value"),
                                               recValues ? el("th", { class: "num" }, "read from the image") : null)),
      el("tbody", {}, names.map((n, i) => el("tr", {}, el("td", {}, n), el("td", { class: "num" }, formatNumber(values[i], 3)),
                                               recValues ? el("td", { class: "num" }, formatNumber(recValues[i], 3)) : null))));
    stepButton.disabled = playButton.disabled = !!frame.done;
    if (frame.done) stopStream();
  };
  startButton.addEventListener("click", async () => {
    stopStream();
    clear(message);
    if (episode) api(`/api/episodes/${episode}`, { method: "DELETE" }).catch(() => {});
    episode = null;
    try {
      const seed = Number(seedInput.value || 0);
      const created = await api("/api/episodes", { method: "POST", body: { policy: policySelect.value, modality: modalitySelect.value, seed } });
      episode = created.id;
      info = created.info;
      show(created.frame);
    } catch (error) { message.append(errorBanner(error)); }
  });
  stepButton.addEventListener("click", async () => {
    if (!episode) return;
    stopStream();
    try { show((await api(`/api/episodes/${episode}/step`, { method: "POST" })).frame); } catch (error) { message.append(errorBanner(error)); }
  });
  playButton.addEventListener("click", () => {
    if (!episode) return;
    if (source) { stopStream(); return; }
    source = new EventSource(`/api/episodes/${episode}/stream?interval_ms=${speed.value}`);
    playButton.textContent = "\u275A\u275A Pause";
    source.addEventListener("frame", (e) => show(JSON.parse(e.data)));
    source.addEventListener("end", stopStream);
    source.onerror = () => stopStream();
  });
  return { node, teardown: () => { stopStream(); if (episode) api(`/api/episodes/${episode}`, { method: "DELETE" }).catch(() => {}); } };
}
