// The experiment the browser test launches: as small as the pipeline allows, so the
// whole test stays well under three minutes on two cores.
export const TINY_EXPERIMENT = {
  preset: "quick",
  choices: { environments: ["simple-shapes"], regimes: ["full"], representations: ["unimodal", "gw"], algorithms: ["ppo"] },
  numbers: { seeds: 2, vae_steps: 50, gw_steps: 50, rl_steps: 2048 },
  badField: "seeds",
  episodeModality: "v",
  timeoutMs: 150000,
};
