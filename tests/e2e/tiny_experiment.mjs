// The experiment the browser test launches: the `smoke` preset cut down to one
// environment and regime, with quick's six representations, so that Figure 3 has quick's
// panel, and an AVAE long enough that the page sees it running with a time left from its
// progress rate (which needs 2 s of it, then up to a second for the server's view): its
// 1000 steps are about 8 s of one core's time (7.7-8.1 ms a step measured), so at least 4 s
// on two idle cores. The whole test took 69 s on the 2-core machine with other work beside
// it (load average 7.6), the AVAE 44 s of it.
export const TINY_EXPERIMENT = {
  preset: "smoke",
  choices: { environments: ["simple-shapes"], regimes: ["full"], representations: ["attr", "v", "gw", "gw_nocycle", "clip", "avae"],
             train_modalities: ["attr", "v"], algorithms: ["ppo"], "robustness.settings": ["switch", "flicker"] },
  numbers: { seeds: 2, eval_episodes: 3, "avae.steps": 1000 },
  // The stage that runs long enough to be sampled with an estimate from its rate (which
  // needs 2 s of it; the server's view may be a second old).
  longStage: "avae/",
  // Typed into the robustness block's grid fields (smoke has none: the defaults otherwise).
  grids: { flicker: "0.2,0.6" },
  badField: "seeds",
  episodePolicy: { representation: "gw", train: "attr" },
  episodeModality: "v",
  // Policy settings (seeds apart): attr, v, and each of the four multimodal ones (GW, GW
  // without cycles, CLIP-like, AVAE) trained on attr and on v.
  policySettings: 10,
  timeoutMs: 150000,
};
