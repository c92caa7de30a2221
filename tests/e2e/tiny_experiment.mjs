// The experiment the browser test launches: the `smoke` preset cut down to one
// environment and regime, so the whole test stays well under three minutes on two cores.
export const TINY_EXPERIMENT = {
  preset: "smoke",
  choices: { environments: ["simple-shapes"], regimes: ["full"], representations: ["attr", "v", "gw"],
             train_modalities: ["attr", "v"], algorithms: ["ppo"], "robustness.settings": ["switch", "flicker"] },
  numbers: { seeds: 2, eval_episodes: 3 },
  // Typed into the robustness block's grid fields (smoke has none: the defaults otherwise).
  grids: { flicker: "0.2,0.6" },
  badField: "seeds",
  episodePolicy: { representation: "gw", train: "attr" },
  episodeModality: "v",
  // Policy settings (seeds apart): attr, v, and GW trained on attr and on v.
  policySettings: 4,
  timeoutMs: 150000,
};
