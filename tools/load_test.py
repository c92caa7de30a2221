#!/usr/bin/python3
"""Bounded load test of `gwrl serve` on loopback (docs/security.md, "Load").

1. Training under load: a VAE stage is trained twice by the server, once alone and once
   while 64 event streams are open and wrk sends --rate API requests per second for
   --seconds; reports wrk's p50/p99 latency and errors and the stage's slowdown.
2. Exhaustion: 256 open event streams plus 128 idle and 128 half-open connections; the
   time /api/health takes to answer while they are open.

  tools/load_test.py --gwrl build/bin/gwrl [--seconds 60] [--rate 300]

Everything runs on 127.0.0.1, is started here and stopped by pid; the figures come
with the machine's load average, since the machine may be shared.
"""
import argparse, json, os, re, shutil, signal, socket, subprocess, sys, tempfile, threading, time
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


WRK_LUA = r"""
local paths = {"/api/health", "/api/experiments", "/api/experiments/1", "/api/experiments/1/stages",
               "/api/experiments/1/metrics", "/api/options"}
local i = 0
request = function()
  i = i + 1
  return wrk.format("GET", paths[(i % #paths) + 1])
end
delay = function() return DELAY_MS end
"""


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


def train_once(gwrl, work, port, steps, load, seconds, rate):
    data = os.path.join(work, f"data-{port}")
    server = start_server(gwrl, data, port)
    try:
        cfg = json.loads(json.dumps(VAE_CONFIG))
        cfg["environments"]["simple-shapes"]["vae"]["steps"] = steps
        exp = api(port, "/api/experiments", {"config": cfg})["id"]
        wait_stage(port, exp, {"running"})
        result = {}
        if load:
            streams = Streams(port, 64)
            conns = 10
            lua = os.path.join(work, "load.lua")
            open(lua, "w").write(WRK_LUA.replace("DELAY_MS", str(int(1000 * conns / rate))))
            wrk = subprocess.run(["wrk", "-t", "2", "-c", str(conns), "-d", f"{seconds}s", "--latency",
                                  "-s", lua, f"http://127.0.0.1:{port}"], capture_output=True, text=True)
            result = parse_wrk(wrk.stdout)
            result["event_bytes_received"] = streams.bytes
            streams.close()
        s = wait_stage(port, exp, {"done", "failed"})
        if s["status"] != "done":
            sys.exit(f"vae stage {s['status']}: {s.get('error')}")
        result["stage_seconds"] = round(s["finished_at"] - s["started_at"], 2) if isinstance(s.get("finished_at"), (int, float)) else None
        return result, s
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
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--rate", type=int, default=300)
    ap.add_argument("--steps", type=int, default=0, help="VAE steps (0: sized to outlast the load)")
    ap.add_argument("--port", type=int, default=18419)
    args = ap.parse_args()
    if not shutil.which("wrk"):
        sys.exit("needs wrk (apt-get install wrk)")
    work = tempfile.mkdtemp(prefix="gwrl_load_")
    out = {"uptime_before": open("/proc/loadavg").read().split()[:3]}
    try:
        out["exhaustion"] = exhaustion(args.gwrl, work, args.port)
        steps = args.steps
        if steps == 0:  # calibrate: a short run gives steps per second
            probe, s = train_once(args.gwrl, work, args.port + 1, 200, False, 0, 0)
            per_s = 200 / max(probe["stage_seconds"], 0.1)
            steps = int(per_s * (args.seconds + 15))
            out["calibration"] = {"steps": 200, "seconds": probe["stage_seconds"]}
        out["vae_steps"] = steps
        alone, _ = train_once(args.gwrl, work, args.port + 2, steps, False, 0, 0)
        loaded, _ = train_once(args.gwrl, work, args.port + 3, steps, True, args.seconds, args.rate)
        out["alone"] = alone
        out["loaded"] = loaded
        if alone["stage_seconds"] and loaded["stage_seconds"]:
            out["slowdown"] = round(loaded["stage_seconds"] / alone["stage_seconds"] - 1, 4)
    finally:
        out["uptime_after"] = open("/proc/loadavg").read().split()[:3]
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
