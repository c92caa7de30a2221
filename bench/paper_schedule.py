#!/usr/bin/python3
"""paper's stages on N nodes of 16 cores, from bench/paper_stages.py's results.json, for
docs/cluster.md. Per stage kind: the time per step (the difference of two step counts)
scaled to paper's counts (100 000 model steps, 510 000 / 205 000 items, 2.5M / 10M policy
steps, 1000 evaluation episodes); a model stage on 16 threads by Amdahl's law fitted to
its environment's VAE on 1 and 2 threads (--fraction overrides the Factory fraction);
policies and evaluations on one core each. The stage graph is paper's (563 stages:
src/experiment/stages.cpp); its critical path, and a list schedule of it (ready stages by
the runner's priorities, each on the first node with enough free cores) on 1, 10, 50 and
200 nodes.

  /usr/bin/python3 bench/paper_schedule.py WORKDIR/results.json [--fraction 0.96]"""
import argparse, json, heapq
ap = argparse.ArgumentParser()
ap.add_argument("results")
ap.add_argument("--fraction", type=float, default=None, help="parallel fraction of the Factory models")
args = ap.parse_args()
M = X = {r["name"]: r for r in json.load(open(args.results))}
CORES = 16
def diff(a, b, n):  # seconds per step from two runs' times to their (single) metric line
    return (a["first_step_at"] - b["first_step_at"]) / n
def amdahl_p(t1, t2):
    return min(1.0, max(0.0, 2 * (1 - t2 / t1)))
def on(t1, p, n=CORES):
    return t1 * ((1 - p) + p / n)
env = {"ss": "simple-shapes", "fa": "factory"}
items = {"ss": 510000, "fa": 205000}
local_items = {"ss": 2200, "fa": 700}
steps_main = {"ss": 4, "fa": 3}
ts = {"ss": 2500000, "fa": 10000000}
t = {}
for s in ("ss", "fa"):
    v1 = diff(M[f"vae {env[s]} w1024 t1"], X[f"vae {env[s]} w1024 t1 1 step"], steps_main[s] - 1)
    v2 = diff(M[f"vae {env[s]} w1024 t2"], X[f"vae {env[s]} w1024 t2 1 step"], steps_main[s] - 1)
    p = amdahl_p(v1, v2) if s == "ss" or args.fraction is None else args.fraction
    enc1 = M[f"vae {env[s]} w1024 t1"]["after_last_step"] / local_items[s]
    enc2 = M[f"vae {env[s]} w1024 t2"]["after_last_step"] / local_items[s]
    pe = amdahl_p(enc1, enc2)
    g1 = diff(M[f"gw {env[s]} paper"], X[f"gw {env[s]} paper 2 steps"], 18)
    a1 = diff(M[f"avae {env[s]} paper"], X[f"avae {env[s]} paper 1 step"], (3 if s == "ss" else 2) - 1)
    ds = M[f"dataset {s if s == 'ss' else 'factory'} {2000 if s == 'ss' else 600}"]["wall"] / local_items[s]
    pa = M[f"policy {env[s]} attr ppo 8192"]["wall"] / 8192
    n = 1024 if s == "ss" else 512
    pv = M[f"policy {env[s]} v ppo {n}"]["wall"] / n
    ne = 64 if s == "ss" else 2
    ev_v = M[f"eval {env[s]} v {ne}"]["wall"] / ne * 1000
    ev_a = M[f"eval {env[s]} attr 1000"]["wall"]
    t[s] = dict(vae1=v1, vae2=v2, p=p, enc1=enc1, enc2=enc2, pe=pe, gw1=g1, avae1=a1, ds=ds, pa=pa, pv=pv,
                ev_a=ev_a, ev_v=ev_v,
                H_dataset=ds * items[s] / 3600,
                H_vae16=(on(v1, p) * 100000 + on(enc1, pe) * items[s]) / 3600,
                H_vae1=(v1 * 100000 + enc1 * items[s]) / 3600,
                H_gw1=g1 * 100000 / 3600, H_gw16=on(g1, p) * 100000 / 3600,
                H_avae1=a1 * 100000 / 3600, H_avae16=on(a1, p) * 100000 / 3600,
                H_pol_attr=pa * ts[s] / 3600, H_pol_v=pv * ts[s] / 3600,
                H_ev_attr=ev_a / 3600, H_ev_v=ev_v / 3600)
t["ss"]["a2c"] = M["policy simple-shapes attr a2c 8192"]["wall"] / 8192
t["ss"]["H_a2c_attr"] = t["ss"]["a2c"] * 2500000 / 3600
for s in t:
    print(s, json.dumps({k: round(v, 5) for k, v in t[s].items()}))

stages = {}
def add(name, kind, cpus, hours, deps):
    stages[name] = (kind, cpus, hours, deps)
for s in ("ss", "fa"):
    T = t[s]
    add(f"dataset/{s}", "dataset", 1, T["H_dataset"], [])
    add(f"vae/{s}", "vae", 16, T["H_vae16"], [f"dataset/{s}"])
    add(f"random/{s}", "random", 1, 0.0, [])
    for reg in ("full", "low"):
        for m in ("gw", "gw_nocycle", "clip"):
            add(f"gw/{s}/{m}/{reg}", "gw", 16, T["H_gw16"], [f"dataset/{s}", f"vae/{s}"])
        add(f"avae/{s}/{reg}", "avae", 16, T["H_avae16"], [f"dataset/{s}"])
    for algo in (["ppo", "a2c"] if s == "ss" else ["ppo"]):
        attr = T["H_a2c_attr"] if algo == "a2c" else T["H_pol_attr"]
        img = T["H_pol_v"] + attr - T["H_pol_attr"]
        for seed in range(5):
            for m in ("attr", "v"):
                pol = f"policy/{s}/{m}/{algo}/{seed}"
                add(pol, "policy", 1, attr if m == "attr" else img, [f"dataset/{s}"] + ([f"vae/{s}"] if m == "v" else []))
                add(f"eval/{s}/{m}/{algo}/{seed}", "eval", 1, T["H_ev_attr"] if m == "attr" else T["H_ev_v"], [pol])
            for m in ("gw", "gw_nocycle", "clip", "avae"):
                for reg in ("full", "low"):
                    model = f"avae/{s}/{reg}" if m == "avae" else f"gw/{s}/{m}/{reg}"
                    for mod in ("attr", "v"):
                        pol = f"policy/{s}/{m}/{reg}/{mod}/{algo}/{seed}"
                        add(pol, "policy", 1, attr if mod == "attr" else img, [model] + ([f"vae/{s}"] if m != "avae" else []))
                        add(f"eval/{s}/{m}/{reg}/{mod}/{algo}/{seed}", "eval", 1, T["H_ev_attr"] + T["H_ev_v"], [pol])
add("report", "report", 1, 0.0, [n for n, v in stages.items() if v[0] == "eval"])
kinds = {}
for v in stages.values():
    kinds[v[0]] = kinds.get(v[0], 0) + 1
print(len(stages), "stages", kinds)
memo = {}
def f(n):
    if n not in memo:
        memo[n] = stages[n][2] + max([f(d) for d in stages[n][3]], default=0)
    return memo[n]
path = ["report"]
while stages[path[-1]][3]:
    path.append(max(stages[path[-1]][3], key=f))
print("critical path %.1f h: %s" % (f("report"), " <- ".join(f"{p} {stages[p][2]:.1f} h" for p in path)))
cpu_h = sum(v[1] * v[2] for v in stages.values())
print("cpu-hours %.0f" % cpu_h)
prio = {"report": 7, "eval": 6, "policy": 5, "gw": 4, "avae": 3, "vae": 3, "random": 2, "dataset": 1}
def schedule(nodes):
    free = [CORES] * nodes
    done = set(); running = []; now = 0.0; pending = set(stages)
    while pending or running:
        ready = sorted((n for n in pending if all(d in done for d in stages[n][3])), key=lambda n: (-prio[stages[n][0]], n))
        for n in ready:
            node = next((i for i in range(nodes) if free[i] >= stages[n][1]), None)
            if node is None: continue
            free[node] -= stages[n][1]
            heapq.heappush(running, (now + stages[n][2], n, node))
            pending.discard(n)
        end, n, node = heapq.heappop(running)
        now = end; free[node] += stages[n][1]; done.add(n)
    return now
for nodes in (1, 10, 50, 200):
    h = schedule(nodes)
    print(f"{nodes} nodes: {h:.1f} h = {h/24:.1f} days")
