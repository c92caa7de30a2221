#!/usr/bin/python3
"""Times paper's stage kinds at its sizes but small step counts, for docs/cluster.md: the
width-1024 VAE of each environment on 1 and 2 threads, the GW and AVAE at paper's sizes, an
attr PPO and A2C policy, an image-side (v) PPO policy through the width-1024 encoder, and
evaluations (1000 attr episodes; v episodes). Each command's wall time and max RSS; for
the trainers also when their metric line (written once, at the last step) appears in
metrics.jsonl, polled every 20 ms; the trainers then run again with fewer steps, and the
difference of those times is the time of the extra steps alone (setup, evaluation and
latents cancel out). Writes WORKDIR/results.json for bench/paper_schedule.py.

  /usr/bin/python3 bench/paper_stages.py build/bin/gwrl WORKDIR   (about 8 minutes on 2 cores)"""
import json, os, subprocess, sys, time, statistics
G = sys.argv[1]
W = sys.argv[2]
BUDGET = float(sys.argv[3]) if len(sys.argv) > 3 else 1200
os.makedirs(W, exist_ok=True)
T0 = time.monotonic()
results = []

def run(name, argv, metrics=None):
    if time.monotonic() - T0 > BUDGET:
        print(f"SKIP {name} (budget)", flush=True)
        results.append({"name": name, "skipped": True})
        return None
    steps = {}
    t = time.monotonic()
    p = subprocess.Popen(["/usr/bin/time", "-f", "%e %M", *argv], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    seen = 0
    while p.poll() is None:
        if metrics and os.path.exists(metrics):
            with open(metrics) as f:
                lines = f.readlines()
            for line in lines[seen:]:
                try:
                    j = json.loads(line)
                except ValueError:
                    break
                steps.setdefault(j["step"], time.monotonic() - t)
                seen += 1
        time.sleep(0.02)
    out, err = p.communicate()
    wall = time.monotonic() - t
    last = err.strip().splitlines()[-1].split() if err.strip() else ["0", "0"]
    r = {"name": name, "wall": round(wall, 2), "rss_mb": round(int(last[1]) / 1024), "rc": p.returncode}
    if steps:
        ks = sorted(steps)
        diffs = [steps[b] - steps[a] for a, b in zip(ks, ks[1:])]
        r.update({"steps": len(ks), "first_step_at": round(steps[ks[0]], 2),
                  "last_step_at": round(steps[ks[-1]], 2),
                  "step_median": round(statistics.median(diffs), 3) if diffs else None,
                  "after_last_step": round(wall - steps[ks[-1]], 2)})
    if p.returncode != 0:
        r["err"] = err[-800:]
    results.append(r)
    print(json.dumps(r), flush=True)
    with open(os.path.join(W, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    return r

d = lambda *p: os.path.join(W, *p)
run("dataset ss 2000", [G, "dataset", "--env", "simple-shapes", "--size", "2000", "--held-out", "200", "--out", d("ss"), "--no-progress"])
run("dataset factory 600", [G, "dataset", "--env", "factory", "--size", "600", "--held-out", "100", "--out", d("fa"), "--no-progress"])
for env, short, steps in (("simple-shapes", "ss", 4), ("factory", "fa", 3)):
    for th in (1, 2):
        out = d(f"vae-{short}-t{th}")
        run(f"vae {env} w1024 t{th}", [G, "train", "vae", "--env", env, "--data", d(short), "--out", out, "--preset", "paper",
            "--steps", str(steps), "--threads", str(th), "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    out = d(f"gw-{short}")
    run(f"gw {env} paper", [G, "train", "gw", "--env", env, "--data", d(short), "--vae", d(f"vae-{short}-t1"), "--out", out,
        "--preset", "paper", "--steps", "20", "--threads", "1", "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
for env, short, steps in (("simple-shapes", "ss", 3), ("factory", "fa", 2)):
    out = d(f"avae-{short}")
    run(f"avae {env} paper", [G, "train", "avae", "--env", env, "--data", d(short), "--out", out, "--preset", "paper",
        "--steps", str(steps), "--threads", "1", "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    run(f"policy {env} attr ppo 8192", [G, "train", "policy", "--env", env, "--obs", "attr", "--timesteps", "8192",
        "--threads", "1", "--out", d(f"p-{short}-attr.ckpt"), "--quiet"])
run("policy simple-shapes attr a2c 8192", [G, "train", "policy", "--env", "simple-shapes", "--obs", "attr", "--algo", "a2c",
    "--timesteps", "8192", "--threads", "1", "--out", d("p-ss-attr-a2c.ckpt"), "--quiet"])
for env, short, n in (("simple-shapes", "ss", 1024), ("factory", "fa", 512)):
    run(f"policy {env} v ppo {n}", [G, "train", "policy", "--env", env, "--obs", "v", "--vae", d(f"vae-{short}-t1", "vae.gwck"),
        "--timesteps", str(n), "--n_steps", str(n // 2), "--batch_size", "128", "--threads", "1",
        "--out", d(f"p-{short}-v.ckpt"), "--quiet"])
for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    run(f"eval {env} attr 1000", [G, "eval", "--policy", d(f"p-{short}-attr.ckpt"), "--episodes", "1000", "--threads", "1", "--json"])
for env, short, n in (("simple-shapes", "ss", 64), ("factory", "fa", 2)):
    run(f"eval {env} v {n}", [G, "eval", "--policy", d(f"p-{short}-v.ckpt"), "--episodes", str(n), "--parallel", str(n), "--threads", "1", "--json"])

# The same trainers with fewer steps (their own directories, the datasets and VAEs above).
b = d
d = lambda *p: os.path.join(W, "fewer", *p)

for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    for th in (1, 2):
        out = d(f"vae-{short}-t{th}")
        run(f"vae {env} w1024 t{th} 1 step", [G, "train", "vae", "--env", env, "--data", b(short), "--out", out, "--preset", "paper",
            "--steps", "1", "--threads", str(th), "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    out = d(f"gw-{short}")
    run(f"gw {env} paper 2 steps", [G, "train", "gw", "--env", env, "--data", b(short), "--vae", b(f"vae-{short}-t1"), "--out", out,
        "--preset", "paper", "--steps", "2", "--threads", "1", "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
for env, short in (("simple-shapes", "ss"), ("factory", "fa")):
    out = d(f"avae-{short}")
    run(f"avae {env} paper 1 step", [G, "train", "avae", "--env", env, "--data", b(short), "--out", out, "--preset", "paper",
        "--steps", "1", "--threads", "1", "--eval-items", "64", "--no-progress"], os.path.join(out, "metrics.jsonl"))
print("total", round(time.monotonic() - T0, 1))
