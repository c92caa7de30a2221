#!/usr/bin/python3
"""Bounded load test of `gwrl serve` on loopback (docs/security.md, "Load").

1. Training under load: a VAE stage, sized to train about --seconds alone, is trained by
   the server --pairs times alone and --pairs times while 64 event streams are open and
   wrk sends --rate API requests per second (paced by the clock, over enough connections
   to keep the rate at the latency seen) until the stage ends; alone and loaded runs
   alternate, so a drift in the machine's load hits both. Reports wrk's rate, p50/p99
   latency and errors, the stage's time in each run, the slowdown, and the CPU seconds the
   server process and the load's clients spent (what the training could not have).
2. Exhaustion: 256 open event streams plus 128 idle and 128 half-open connections; the
   time /api/health takes to answer while they are open.
3. Wake-ups: the server's thread wake-ups (context switches, all threads, from /proc) per
   API request, --rate requests a second for 10 s on an idle server: what each request
   costs a training stage in preemptions, whatever the machine's speed.

  tools/load_test.py --gwrl build/bin/gwrl [--seconds 60] [--rate 300] [--pairs 2] [--vae-width 8]

Everything runs on 127.0.0.1, is started here and stopped by pid; the figures come
with the machine's load average, since the machine may be shared.
"""
import argparse, json, os, re, resource, shutil, signal, socket, statistics, subprocess, sys, tempfile, threading, time
import urllib.request

VAE_CONFIG = {
    "name": "load", "seed": 0,
    "environments": {"simple-shapes": {
        "algorithms": ["ppo"], "dataset": {"size": 512, "held_out": 64},
        "vae": {"width": 8, "steps": 0, "batch_size": 64}}},
    "regimes": ["full"], "representations": ["v"], "train_modalities": ["v"],
    "seeds": 1, "eval_episodes": 3}


def start_server(gwrl, data, port):
    p = subprocess.Popen([gwrl, "serve", "--port", str(port), "--data", data, "--jobs", "1"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = p.stdout.readline()
    if "serving" not in line:
        p.kill()
        sys.exit(f"server did not start: {line}")
    threading.Thread(target=lambda: [None for _ in p.stdout], daemon=True).start()
    return p


def stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGTERM)
            p.wait(timeout=10)


def api(port, path, body=None, method=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method=method or ("POST" if body else "GET"),
                                 data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def vae_stage(port, exp):
    for s in api(port, f"/api/experiments/{exp}/stages")["stages"]:
        if s["kind"] == "vae":
            return s
    sys.exit("no vae stage")


def wait_stage(port, exp, status_in, timeout=900):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        s = vae_stage(port, exp)
        if s["status"] in status_in:
            return s
        time.sleep(0.2)
    sys.exit(f"vae stage not {status_in} after {timeout} s")


class Streams:
    """n open /api/events streams (or half-open / idle connections), read in one thread."""
    def __init__(self, port, n, request=b"GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"):
        self.socks = []
        for _ in range(n):
            s = socket.create_connection(("127.0.0.1", port))
            if request:
                s.sendall(request)
            s.setblocking(False)
            self.socks.append(s)
        self.bytes = 0
        self.stop = False
        self.thread = threading.Thread(target=self.read, daemon=True)
        self.thread.start()

    def read(self):
        import select
        while not self.stop:
            r, _, _ = select.select(self.socks, [], [], 0.2)
            for s in r:
                try:
                    self.bytes += len(s.recv(65536))
                except OSError:
                    pass

    def close(self):
        self.stop = True
        self.thread.join()
        for s in self.socks:
            s.close()


def health_latency(port, timeout=10):
    t0 = time.monotonic()
    try:
        api(port, "/api/health")
        return time.monotonic() - t0
    except Exception:
        return None


# Paced by the clock, not per connection: each wrk thread sends its share of the rate at
# fixed times (a connection waits for the next free time slot), so the rate holds whatever
# the latency as long as connections are free; a slot missed is not made up in a burst.
WRK_LUA = r"""
local ffi = require("ffi")
ffi.cdef[[
typedef struct { long tv_sec; long tv_nsec; } gwrl_timespec;
int clock_gettime(int clk, gwrl_timespec *tp);
]]
local ts = ffi.new("gwrl_timespec")
local function now_ms()
  ffi.C.clock_gettime(1, ts)  -- CLOCK_MONOTONIC
  return tonumber(ts.tv_sec) * 1000 + tonumber(ts.tv_nsec) / 1e6
end
local paths = {"/api/health", "/api/experiments", "/api/experiments/1", "/api/experiments/1/stages",
               "/api/experiments/1/metrics", "/api/options"}
local i = 0
local interval = INTERVAL_MS  -- per thread
local next_at = nil
request = function()
  i = i + 1
  return wrk.format("GET", paths[(i % #paths) + 1])
end
delay = function()
  local now = now_ms()
  if next_at == nil or next_at < now then next_at = now end
  local wait = next_at - now
  next_at = next_at + interval
  return math.floor(wait)
end
"""


def write_wrk_script(work, name, rate, threads):
    """The paced script for wrk with `threads` threads sending `rate` requests/s in all."""
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(WRK_LUA.replace("INTERVAL_MS", repr(1000.0 * threads / rate)))
    return path


def parse_wrk(text):
    out = {}
    m = re.search(r"Requests/sec:\s+([\d.]+)", text)
    out["requests_per_s"] = float(m.group(1)) if m else None
    m = re.search(r"(\d+) requests in", text)
    out["requests"] = int(m.group(1)) if m else None
    for pct in ("50", "99"):
        m = re.search(rf"\s{pct}%\s+([\d.]+)(us|ms|s)", text)
        if m:
            v = float(m.group(1)) * {"us": 1e-3, "ms": 1, "s": 1e3}[m.group(2)]
            out[f"p{pct}_ms"] = round(v, 3)
    errs = re.search(r"Socket errors: (.*)", text)
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", text)
    out["socket_errors"] = errs.group(1) if errs else "none"
    out["non_2xx"] = int(non2xx.group(1)) if non2xx else 0
    return out


def cpu_seconds(pid):
    """User + system CPU seconds of a process so far (all its threads)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def launch_vae(port, steps):
    """Launches the experiment of the one VAE stage, `steps` steps; returns its id."""
    cfg = json.loads(json.dumps(VAE_CONFIG))
    cfg["environments"]["simple-shapes"]["vae"]["steps"] = steps
    return api(port, "/api/experiments", {"config": cfg})["id"]


def start_load(port, work, rate, conns):
    """64 event streams and wrk at `rate` requests/s over `conns` connections, until
    stop_load: wrk runs longer than any stage, and stop_load stops it (SIGINT: wrk then
    reports)."""
    streams = Streams(port, 64)
    lua = write_wrk_script(work, "load.lua", rate, 2)
    wrk = subprocess.Popen(["wrk", "-t", "2", "-c", str(conns), "-d", "3600s", "--latency", "-s", lua,
                            f"http://127.0.0.1:{port}"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return streams, wrk


def stop_load(load):
    """wrk's figures (parse_wrk) and the bytes of events the streams received."""
    streams, wrk = load
    wrk.send_signal(signal.SIGINT)
    text = wrk.communicate(timeout=30)[0]
    streams.close()
    result = parse_wrk(text)
    result["event_bytes_received"] = streams.bytes
    return result


def train_once(gwrl, work, port, steps, load=None):
    """Trains the VAE stage once; with load {rate, connections}, under load until it ends."""
    data = os.path.join(work, f"data-{port}")
    server = start_server(gwrl, data, port)
    try:
        exp = launch_vae(port, steps)
        wait_stage(port, exp, {"running"})
        cpu0 = cpu_seconds(server.pid)
        result = {}
        if load:
            self0, kids0 = os.times(), resource.getrusage(resource.RUSAGE_CHILDREN)
            running = start_load(port, work, load["rate"], load["connections"])
            perf = None
            if load.get("perf"):  # a CPU profile of the server (training and serving) under load
                perf = subprocess.Popen(["perf", "record", "-e", "cpu-clock", "-F", "499", "-g",
                                         "-p", str(server.pid), "-o", load["perf"]],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            t0 = time.monotonic()
            try:
                s = wait_stage(port, exp, {"done", "failed"})
            finally:
                result = stop_load(running)
                if perf:
                    perf.send_signal(signal.SIGINT)
                    perf.wait(timeout=60)
            load_s = time.monotonic() - t0
            self1, kids1 = os.times(), resource.getrusage(resource.RUSAGE_CHILDREN)
            result["load_seconds"] = round(load_s, 1)
            result["wrk_cpu_s"] = round(kids1.ru_utime + kids1.ru_stime - kids0.ru_utime - kids0.ru_stime, 2)
            result["client_python_cpu_s"] = round(self1.user + self1.system - self0.user - self0.system, 2)
        else:
            s = wait_stage(port, exp, {"done", "failed"})
        result["server_cpu_s"] = round(cpu_seconds(server.pid) - cpu0, 2)
        if s["status"] != "done":
            sys.exit(f"vae stage {s['status']}: {s.get('error')}")
        result["stage_seconds"] = round(s["finished_at"] - s["started_at"], 2) if isinstance(s.get("finished_at"), (int, float)) else None
        return result, s
    finally:
        stop(server)


def step_times(data, stage_id):
    """(time, step) of every logged step of a stage, from the store's metric points."""
    import sqlite3
    db = sqlite3.connect(f"file:{os.path.join(data, 'gwrl.db')}?mode=ro", uri=True, timeout=30)
    try:
        rows = db.execute("SELECT step, MIN(time) FROM metrics WHERE stage_id = ? GROUP BY step "
                          "ORDER BY step", (stage_id,)).fetchall()
    finally:
        db.close()
    return [(t, step) for step, t in rows]


def phase_rate(points, begin, end):
    """Steps per second between the first and the last logged step inside [begin, end]."""
    inside = [(t, s) for t, s in points if begin <= t <= end]
    if len(inside) < 2 or inside[-1][0] <= inside[0][0]:
        return None
    return (inside[-1][1] - inside[0][1]) / (inside[-1][0] - inside[0][0])


def bootstrap_ci(values, draws=10000, seed=0):
    import random
    rng = random.Random(seed)
    means = sorted(statistics.mean(rng.choices(values, k=len(values))) for _ in range(draws))
    return [round(means[int(0.025 * draws)], 4), round(means[int(0.975 * draws) - 1], 4)]


def renice_serving(pid, nice, serving):
    """`nice` for the server's threads in `serving` (those there before the stage started),
    0 for the others (the stage's own and its OpenMP threads, which inherited it)."""
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            os.setpriority(os.PRIO_PROCESS, int(tid), nice if tid in serving else 0)
        except ProcessLookupError:  # the thread ended
            pass
        except PermissionError:
            sys.exit("--serve-nice needs root: the stage's threads inherit the nice value "
                     "and only root can lower it back to 0")


def alternating(gwrl, work, port, phase_s, phases, rate, conns, serve_nice=0, settle_s=1.5):
    """One long VAE stage; the load goes on and off in phases of `phase_s` seconds (in the
    order off, on, on, off, ...: each pair holds one of each, and a linear drift cancels
    over two pairs), and each phase's training rate comes from the store's (time, step)
    points inside it, the first `settle_s` seconds left out. Drifts of the machine's speed
    slower than a pair cancel out of each pair's ratio."""
    data = os.path.join(work, f"data-{port}")
    server = start_server(gwrl, data, port)
    try:
        serving = set(os.listdir(f"/proc/{server.pid}/task"))
        if serve_nice:
            renice_serving(server.pid, serve_nice, serving)
        exp = launch_vae(port, 1000000)  # cancelled after the phases
        stage = wait_stage(port, exp, {"running"})
        time.sleep(3)  # past the stage's start-up (dataset, first steps)
        if serve_nice:
            renice_serving(server.pid, serve_nice, serving)
        windows, loaded_stats = [], []
        for i in range(phases):
            on = (i % 4) in (1, 2)
            load = start_load(port, work, rate, conns) if on else None
            t0 = time.time()
            time.sleep(phase_s)
            t1 = time.time()
            if load:
                loaded_stats.append(stop_load(load))
            windows.append((on, t0 + settle_s, t1))
        api(port, f"/api/experiments/{exp}/cancel", {}, method="POST")
        wait_stage(port, exp, {"cancelled", "failed", "done"}, timeout=120)
        points = step_times(data, stage["id"])
    finally:
        stop(server)
    rates = [(on, phase_rate(points, b, e)) for on, b, e in windows]
    pairs = []
    for k in range(0, len(rates) - 1, 2):
        (on_a, ra), (on_b, rb) = rates[k], rates[k + 1]
        if ra and rb:
            alone, loaded = (rb, ra) if on_a else (ra, rb)
            pairs.append(round(alone / loaded - 1, 4))
    alone_r = [r for on, r in rates if not on and r]
    loaded_r = [r for on, r in rates if on and r]
    return {"phase_s": phase_s, "phases": phases, "serve_nice": serve_nice, "logged_steps": len(points),
            "rates_steps_per_s": [[on, round(r, 3) if r else None] for on, r in rates],
            "slowdown_per_pair": pairs,
            "slowdown_mean_of_pairs": round(statistics.mean(pairs), 4) if pairs else None,
            "slowdown_ci95": bootstrap_ci(pairs) if len(pairs) > 1 else None,
            "slowdown_of_mean_rates": round(statistics.mean(alone_r) / statistics.mean(loaded_r) - 1, 4)
            if alone_r and loaded_r else None,
            "requests_per_s": [r["requests_per_s"] for r in loaded_stats],
            "p50_ms": [r.get("p50_ms") for r in loaded_stats],
            "p99_ms": [r.get("p99_ms") for r in loaded_stats],
            "errors": sum((r["socket_errors"] != "none") + r["non_2xx"] for r in loaded_stats)}


def context_switches(pid):
    """(voluntary, involuntary) context switches of all a process's threads so far."""
    vol = invol = 0
    for status in os.listdir(f"/proc/{pid}/task"):
        try:
            text = open(f"/proc/{pid}/task/{status}/status").read()
        except OSError:  # the thread ended
            continue
        vol += int(re.search(r"^voluntary_ctxt_switches:\s+(\d+)", text, re.M).group(1))
        invol += int(re.search(r"^nonvoluntary_ctxt_switches:\s+(\d+)", text, re.M).group(1))
    return vol, invol


def wakeups(gwrl, work, port, rate):
    server = start_server(gwrl, os.path.join(work, "data-wakeups"), port)
    try:
        lua = write_wrk_script(work, "wakeups.lua", rate, 2)
        time.sleep(1)
        v0, n0 = context_switches(server.pid)
        text = subprocess.run(["wrk", "-t", "2", "-c", "30", "-d", "10s", "-s", lua,
                               f"http://127.0.0.1:{port}"], capture_output=True, text=True).stdout
        v1, n1 = context_switches(server.pid)
        requests = parse_wrk(text)["requests"] or 1
        return {"requests": requests, "voluntary_per_request": round((v1 - v0) / requests, 3),
                "involuntary_per_request": round((n1 - n0) / requests, 3)}
    finally:
        stop(server)


def exhaustion(gwrl, work, port):
    server = start_server(gwrl, os.path.join(work, "data-exhaust"), port)
    try:
        before = [health_latency(port) for _ in range(5)]
        streams = Streams(port, 256)
        idle = Streams(port, 128, request=None)
        half = Streams(port, 128, request=b"GET /api/health HTTP/1.1\r\nHo")
        time.sleep(0.5)
        during = [health_latency(port) for _ in range(10)]
        half.close(); idle.close(); streams.close()
        return {"health_s_before": before, "health_s_during": during,
                "max_during_s": max((d for d in during if d is not None), default=None),
                "unanswered": sum(d is None for d in during)}
    finally:
        stop(server)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gwrl", required=True)
    ap.add_argument("--seconds", type=int, default=60, help="the stage's time alone, sized by a probe")
    ap.add_argument("--rate", type=int, default=300, help="API requests per second under load")
    ap.add_argument("--connections", type=int, default=0,
                    help="wrk connections (0: the rate times 0.1 s, at least 16)")
    ap.add_argument("--pairs", type=int, default=2, help="alone/loaded runs of the stage")
    ap.add_argument("--steps", type=int, default=0, help="VAE steps (0: sized to train --seconds)")
    ap.add_argument("--vae-width", type=int, default=8,
                    help="the stage's VAE width (8: a small one, whose second thread barely pays; "
                         "64: the one quick and standard train)")
    ap.add_argument("--port", type=int, default=18419)
    ap.add_argument("--skip-exhaustion", action="store_true", help="and the wake-up count")
    ap.add_argument("--perf", default="", help="perf record the server under load into this file")
    ap.add_argument("--alternate", type=float, default=0,
                    help="instead of alone/loaded runs: one long stage, the load on and off in "
                         "phases of this many seconds")
    ap.add_argument("--phases", type=int, default=24, help="with --alternate: phases (a multiple of 4)")
    ap.add_argument("--serve-nice", type=int, default=0,
                    help="with --alternate: the nice value of the server's threads but the stage's")
    args = ap.parse_args()
    VAE_CONFIG["environments"]["simple-shapes"]["vae"]["width"] = args.vae_width
    if not shutil.which("wrk"):
        sys.exit("needs wrk (apt-get install wrk)")
    conns = args.connections or max(16, args.rate // 10)
    work = tempfile.mkdtemp(prefix="gwrl_load_")
    out = {"loadavg_before": open("/proc/loadavg").read().split()[:3],
           "rate_asked": args.rate, "connections": conns, "vae_width": args.vae_width}
    port = args.port
    try:
        if not args.skip_exhaustion:
            out["exhaustion"] = exhaustion(args.gwrl, work, port)
            port += 1
            out["wakeups"] = wakeups(args.gwrl, work, port, args.rate)
        if args.alternate:
            out["alternating"] = alternating(args.gwrl, work, port + 2, args.alternate, args.phases,
                                             args.rate, conns, args.serve_nice)
        else:
            steps = args.steps
            if steps == 0:  # calibrate: two short runs give the fixed cost and the time per step
                port += 1
                a, _ = train_once(args.gwrl, work, port, 50)
                port += 1
                b, _ = train_once(args.gwrl, work, port, 150)
                per_step = max((b["stage_seconds"] - a["stage_seconds"]) / 100, 1e-3)
                fixed = max(a["stage_seconds"] - 50 * per_step, 0)
                steps = max(50, int((args.seconds - fixed) / per_step))
                out["calibration"] = {"50_steps_s": a["stage_seconds"], "150_steps_s": b["stage_seconds"]}
            out["vae_steps"] = steps
            runs = []
            for pair in range(args.pairs):
                # ABBA order: the machine's speed drifts over minutes (the same stage's CPU
                # seconds fell 40% over four runs on an idle VM), so alternate which run of a
                # pair goes first and a linear drift cancels out of the mean.
                for loaded in (False, True) if pair % 2 == 0 else (True, False):
                    port += 1
                    r, _ = train_once(args.gwrl, work, port, steps,
                                      {"rate": args.rate, "connections": conns, "perf": args.perf}
                                      if loaded else None)
                    r["loaded"] = loaded
                    r["loadavg_after"] = open("/proc/loadavg").read().split()[:3]
                    runs.append(r)
                    print(json.dumps(r), file=sys.stderr, flush=True)
            out["runs"] = runs
            alone = [r["stage_seconds"] for r in runs if not r["loaded"]]
            loaded = [r["stage_seconds"] for r in runs if r["loaded"]]
            out["alone_s"], out["loaded_s"] = alone, loaded
            out["slowdown_of_means"] = round(statistics.mean(loaded) / statistics.mean(alone) - 1, 4)
            out["slowdown_per_pair"] = [round(l / a - 1, 4) for a, l in zip(alone, loaded)]
            busy = [r for r in runs if r["loaded"]]
            out["requests_per_s"] = [r["requests_per_s"] for r in busy]
            out["p50_ms"] = [r.get("p50_ms") for r in busy]
            out["p99_ms"] = [r.get("p99_ms") for r in busy]
            out["errors"] = [{"socket": r["socket_errors"], "non_2xx": r["non_2xx"]} for r in busy]
    finally:
        out["loadavg_after"] = open("/proc/loadavg").read().split()[:3]
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
