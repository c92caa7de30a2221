// Live episode: a trained policy plays one episode, acting from the modality chosen
// here (possibly not the one it was trained on: zero-shot transfer). Each frame shows
// the observation image, reward, action and attributes, and beside the image what the
// GW reconstructs from the other modality. Play streams frames by server-sent events;
// pausing closes the stream, Step asks for one frame. The sensor controls cut the camera
// or the attributes, add noise, or restore them while the episode runs (the policy then
// acts from what is left, and the reconstruction shows what the GW makes of it); the
// timeline under the frames marks the steps where the input changed.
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
  const cutCamera = el("input", { type: "checkbox", id: "sensor-camera-cut" });
  const cutAttributes = el("input", { type: "checkbox", id: "sensor-attributes-cut" });
  const noiseInput = el("input", { id: "sensor-noise", type: "number", min: 0, max: 10, step: 0.05, value: 0, style: "width: 5rem" });
  const applySensors = el("button", { id: "sensor-apply", type: "button", class: "secondary" }, "Apply");
  const restoreSensors = el("button", { id: "sensor-restore", type: "button", class: "secondary" }, "Restore");
  const sensorPanel = el("div", { class: "controls panel sensors", id: "episode-sensors", hidden: true },
    el("strong", {}, "Sensors"), el("label", { class: "inline" }, cutCamera, " cut the camera"),
    el("label", { class: "inline" }, cutAttributes, " cut the attributes"),
    el("label", {}, "noise (Gaussian s)", noiseInput), applySensors, restoreSensors,
    el("span", { class: "hint", id: "sensor-reading" }, ""));
  const timeline = el("div", { class: "timeline", id: "episode-timeline" });
  const stage = el("div", { class: "episode", hidden: true }, imageBox, reconBox,
                   el("div", {}, facts, el("h3", {}, "Attributes (normalised, what attr policies see)"), attrTable,
                      el("h3", {}, "State"), stateList));
  const node = el("section", {}, el("h1", {}, "Live episode"), message,
    policies.length ? null : el("div", { class: "banner info" }, "No trained policies yet: run an experiment until its policy stages finish."),
    el("div", { class: "controls panel" },
       el("label", {}, "policy", policySelect), el("label", {}, "acts from", modalitySelect),
       el("label", {}, "episode seed", seedInput), startButton, playButton, stepButton, el("label", {}, "speed", speed)),
    sensorPanel, stage, timeline);

  let episode = null, source = null, info = null, rewards = [];
  // Rewards per step, with a mark where the sensors changed (frame.input_changes).
  const drawTimeline = (frame) => {
    rewards[frame.step] = frame.reward;
    const max = (info && info.max_steps) || rewards.length || 1;
    const w = 600, h = 56, dx = w / max;
    const values = rewards.filter((r) => typeof r === "number");
    const lo = Math.min(0, ...values), hi = Math.max(0, ...values), span = hi - lo || 1;
    const ns = "http://www.w3.org/2000/svg";
    const svg = document.createElementNS(ns, "svg");
    svg.setAttribute("viewBox", `0 0 ${w} ${h + 14}`);
    svg.setAttribute("width", w);
    const add = (tag, attrs, text) => {
      const n = document.createElementNS(ns, tag);
      for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, v);
      if (text) n.textContent = text;
      svg.append(n);
      return n;
    };
    add("rect", { x: 0, y: 0, width: w, height: h, fill: "none", stroke: "#ccc" });
    rewards.forEach((r, i) => {
      if (typeof r !== "number" || i === 0) return;
      const y0 = h * (hi - Math.max(r, 0)) / span, y1 = h * (hi - Math.min(r, 0)) / span;
      add("rect", { x: (i - 1) * dx, y: y0, width: Math.max(dx - 0.5, 0.5), height: Math.max(y1 - y0, 0.5), fill: r >= 0 ? "#2ca02c" : "#d62728" });
    });
    add("line", { x1: frame.step * dx, y1: 0, x2: frame.step * dx, y2: h, stroke: "#000" });
    for (const c of frame.input_changes || []) {
      const x = c.step * dx;
      const mark = add("line", { x1: x, y1: 0, x2: x, y2: h + 4, stroke: "#ff7f0e", "stroke-width": 2, class: "input-change", "data-step": c.step });
      add("title", {}, `step ${c.step}: ${c.label}`);
      mark.append(svg.lastChild);
      add("text", { x: x + 2, y: h + 12, "font-size": 10, fill: "#ff7f0e" }, c.label);
    }
    clear(timeline).append(el("div", { class: "hint" }, "Reward per step; orange marks: the input changed"), svg);
  };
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
    const sensors = frame.sensors || {};
    sensorPanel.hidden = false;
    applySensors.disabled = restoreSensors.disabled = !!frame.done;
    cutCamera.checked = sensors.camera === false;
    cutAttributes.checked = sensors.attributes === false;
    if (document.activeElement !== noiseInput) noiseInput.value = sensors.noise ?? 0;
    const readingLabels = { attr: "the attributes", v: "the image", fused: "both (fused)", none: "a dead sensor" };
    document.getElementById("sensor-reading").textContent = sensors.reading ? `the policy reads ${readingLabels[sensors.reading] || sensors.reading}` : "";
    drawTimeline(frame);
    if (frame.done) stopStream();
  };
  const setSensors = async (body) => {
    if (!episode) return;
    try { show((await api(`/api/episodes/${episode}/sensors`, { method: "POST", body })).frame); } catch (error) { message.append(errorBanner(error)); }
  };
  applySensors.addEventListener("click", () => setSensors({ camera: !cutCamera.checked, attributes: !cutAttributes.checked, noise: Number(noiseInput.value || 0) }));
  restoreSensors.addEventListener("click", () => setSensors({ camera: true, attributes: true, noise: 0 }));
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
      rewards = [];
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
