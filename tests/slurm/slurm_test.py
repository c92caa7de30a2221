#!/usr/bin/python3
"""The Slurm executor on a real one-node cluster (tests/slurm/cluster.py), three checks:

1. `gwrl run --preset smoke --executor slurm` gives the local executor's result rows, row
   for row, although its controller is SIGKILLed mid-run and resumed with `--resume 1`
   alone (the experiment keeps its executor block): the second controller re-attaches to
   the jobs still queued or running (by job id, name and comment, array tasks too) and
   submits no stage twice; no stage finished before the kill runs again; the policies and
   evaluations that became ready together went out as job arrays.
2. Two tasks of a small experiment's policy array are `scancel`led, one as soon as it runs
   and one still pending (a pending task's cancel leaves no trace in Slurm): their stages
   fail with Slurm's state (CANCELLED), their dependents are blocked, every other stage
   finishes. A cancel within ~50 ms of a job's start loses its SIGTERM (Slurm signals no
   process yet), so the job runs on and seals its outputs: the stage must fail all the same
   (the controller adopts outputs only if sealed before Slurm ended the job); which way the
   job ended (its status file: cancelled or done) is printed.
3. Real time limits: a policy gets USR1 before its limit, requeues and resumes from its
   checkpoint; another hits its limit without requeue and fails with Slurm's TIMEOUT.
4. `gwrl serve` (the dashboard's API): /api/options offers the slurm executor since sbatch
   is found (and a server without Slurm's tools in PATH neither offers nor takes it); an
   experiment launched through the API with an executor block of its own runs as Slurm
   jobs beside the server's local default; the server stopped while its policy job runs
   and started again re-attaches to that job (the block is stored with the experiment);
   cancelling the experiment through the API scancels the job: Slurm says CANCELLED, the
   stage and the experiment read cancelled, nothing of it stays queued. With --node, the
   launch form in headless Chromium (tests/e2e/launch_slurm.mjs) offers the executor
   block, refuses a bad field by its name, launches as Slurm jobs, and the experiment page
   shows the running stage's job id and state.
5. The daemons are stopped by pid whatever happens; skipped (exit 77) only when munged,
   slurmctld or slurmd is not installed.

  slurm_test.py --gwrl build/bin/gwrl [--keep] [--node /usr/bin/node]
"""
import argparse, json, os, re, shutil, signal, sqlite3, subprocess, sys, tempfile, time
import urllib.error, urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cluster  # noqa: E402


def fail(msg):
    raise AssertionError(msg)


def results_csv(gwrl, data, exp=1):
    p = subprocess.run([gwrl, "results", "--experiment", str(exp), "--format", "csv", "--data", data],
                       capture_output=True, text=True, check=True)
    return p.stdout


def db_rows(data, sql, args=()):
    db = sqlite3.connect(os.path.join(data, "gwrl.db"), timeout=30)
    try:
        return list(db.execute(sql, args))
    finally:
        db.close()


def our_jobs(env, data):
    """[(id, name, state)] of the jobs whose comment is this data directory's."""
    p = subprocess.run(["squeue", "--me", "--states=all", "--array", "-h", "-o", "%i|%j|%T|%k"],
                       env=env, capture_output=True, text=True)
    jobs = []
    for line in p.stdout.splitlines():
        f = line.split("|", 3)
        if len(f) == 4 and f[3] == "gwrl " + os.path.abspath(data):
            jobs.append((f[0], f[1], f[2]))
    return jobs


def submissions(data):
    """{stage dir name: [job ids]} from every stage's .job/submissions."""
    out = {}
    cache = os.path.join(data, "cache")
    for d in sorted(os.listdir(cache)):
        p = os.path.join(cache, d, ".job", "submissions")
        if os.path.exists(p):
            with open(p) as f:
                out[d.removesuffix(".partial")] = [line.split()[0] for line in f if line.strip()]
    return out


def stage_dir_of(data, job):
    """The cache directory name (kind-hash, or kind-hash.partial) of the stage whose job id
    (123, or 123_4 for an array task) is `job`; None if no stage has it."""
    cache = os.path.join(data, "cache")
    for d in os.listdir(cache):
        try:
            with open(os.path.join(cache, d, ".job", "job_id")) as f:
                if f.read().strip() == job:
                    return d
        except OSError:
            pass
    return None


def progress(data, job):
    """The progress a stage's job last reported (0 before its first report)."""
    d = stage_dir_of(data, job)
    if d is None:
        return 0.0
    p = os.path.join(data, "cache", d, ".job", "progress")
    try:
        with open(p) as f:
            return float(f.read() or 0)
    except (OSError, ValueError):
        return 0.0


def wait_until(cond, what, timeout, proc=None, log=None):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return
        if proc is not None and proc.poll() is not None:
            tail = f":\n{open(log).read()[-3000:]}" if log else ""
            fail(f"the controller exited ({proc.returncode}) while waiting for {what}{tail}")
        time.sleep(0.2)
    fail(f"timed out after {timeout} s waiting for {what}")


def check_kill_and_resume(gwrl, env, work):
    ref = os.path.join(work, "local")
    t0 = time.monotonic()
    subprocess.run([gwrl, "run", "--preset", "smoke", "--data", ref, "--quiet"], check=True,
                   capture_output=True, timeout=600)
    local_s = time.monotonic() - t0
    expected = results_csv(gwrl, ref)
    if len(expected.splitlines()) < 2:
        fail("the local reference run produced no result rows")

    data = os.path.join(work, "slurm")
    cmd = [gwrl, "run", "--preset", "smoke", "--data", data, "--quiet", "--executor", "slurm",
           "--slurm-poll", "0.5"]
    log1 = open(os.path.join(work, "controller1.log"), "w")
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, env=env, stdout=log1, stderr=subprocess.STDOUT)
    try:
        # Kill once a few stages are done and a job is in the queue, so that both
        # finished and unfinished work meet the second controller.
        def mid_run():
            if not os.path.exists(os.path.join(data, "gwrl.db")):
                return False
            try:
                done = db_rows(data, "SELECT count(*) FROM stages WHERE status='done'")[0][0]
            except sqlite3.OperationalError:  # the store is still creating its tables
                return False
            live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING")]
            return done >= 4 and live
        wait_until(mid_run, "4 stages done and a job queued", 400, p)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    done_before = {k for (k,) in db_rows(data, "SELECT key FROM stages WHERE status='done'")}
    live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING")]
    before = submissions(data)

    # Resumed by id alone: the experiment keeps its executor block (--executor slurm and
    # --slurm-poll), so it re-attaches to its jobs instead of running the stages here.
    log2_path = os.path.join(work, "controller2.log")
    with open(log2_path, "w") as log2:
        r = subprocess.run([gwrl, "run", "--resume", "1", "--data", data, "--quiet"], env=env,
                           stdout=log2, stderr=subprocess.STDOUT, timeout=600)
    slurm_s = time.monotonic() - t0
    log2_text = open(log2_path).read()
    if r.returncode != 0:
        fail(f"the resumed controller exited {r.returncode}:\n{log2_text[-3000:]}")
    got = results_csv(gwrl, data)
    if got != expected:
        fail("slurm results differ from the local executor's:\n--- local\n" + expected[:2000] +
             "\n--- slurm\n" + got[:2000])
    after = submissions(data)
    twice = {d: ids for d, ids in after.items() if len(ids) != 1}
    if twice:
        fail(f"stages submitted other than once: {twice}")
    for d, ids in before.items():
        if after.get(d) != ids:
            fail(f"{d}: submitted again after the restart ({ids} -> {after.get(d)})")
    # (a job may also have ended between the kill and the restart: then it is adopted)
    if live and "re-attached to slurm job" not in log2_text and "adopting" not in log2_text:
        fail(f"jobs {live} were queued at the kill but the new controller did not re-attach:\n" +
             log2_text[-3000:])
    # No stage that was done before the kill ran again; every stage is done.
    for stage_id, key in db_rows(data, "SELECT id, key FROM stages"):
        outcomes = [o for (o,) in db_rows(data, "SELECT outcome FROM stage_runs WHERE stage_id=? "
                                                "ORDER BY id", (stage_id,))]
        if key in done_before and outcomes.count("done") != 1:
            fail(f"{key} was done before the kill, then ran again: {outcomes}")
    # Every metric point once, although the restart imported the jobs' metric files again
    # from the offsets the killed controller left.
    twice = db_rows(data, "SELECT stage_id, name, step, count(*) FROM metrics "
                          "GROUP BY stage_id, name, step HAVING count(*) > 1 LIMIT 5")
    if twice:
        fail(f"metric points imported more than once (stage, name, step, count): {twice}")
    points = db_rows(data, "SELECT count(*) FROM metrics")[0][0]
    local_points = db_rows(ref, "SELECT count(*) FROM metrics")[0][0]
    if points != local_points:
        fail(f"{points} metric points, the local run has {local_points}")
    statuses = {s for (s,) in db_rows(data, "SELECT status FROM stages")}
    if statuses != {"done"}:
        fail(f"stage statuses after the resume: {statuses}")
    # The policies and evaluations that became ready together went out as job arrays.
    jobs = [ids[0] for ids in after.values()]
    arrays = {}
    for j in jobs:
        if "_" in j:
            arrays.setdefault(j.split("_")[0], []).append(j)
    if not any(len(tasks) >= 2 for tasks in arrays.values()):
        fail(f"no job array of two or more stages: {sorted(jobs)}")
    sbatch_calls = len(arrays) + sum(1 for j in jobs if "_" not in j)
    rows = len(expected.splitlines()) - 1
    print(f"kill/resume: {len(jobs)} stages in {sbatch_calls} sbatch calls "
          f"({len(arrays)} arrays); ")
    print(f"kill/resume: {rows} result rows equal the local run's; {sum(map(len, after.values()))} "
          f"jobs, {len(live)} queued at the kill and re-attached; local {local_s:.1f} s, "
          f"slurm {slurm_s:.1f} s")


def small_config(path, seed, seeds, timesteps):
    cfg = {
        "name": "slurm-small", "seed": seed,
        "environments": {"simple-shapes": {
            "algorithms": ["ppo"], "dataset": {"size": 256, "held_out": 64},
            "ppo": {"timesteps": timesteps, "n_steps": 256, "batch_size": 64, "epochs": 2}}},
        "regimes": ["full"], "representations": ["attr"], "train_modalities": ["attr"],
        "seeds": seeds, "eval_episodes": 3}
    with open(path, "w") as f:
        json.dump(cfg, f)


def check_scancel(gwrl, env, work):
    """scancel from outside, of a running policy task and of a pending one (the array is
    throttled to 1 of its 3 tasks): both stages fail with Slurm's CANCELLED, their evals
    and the report are blocked, the rest is done. A pending task cancelled while another
    one pends beside it leaves no trace in Slurm (scontrol: "not found"; the last pending
    task is the array's own record and stays listed), so the controller names it from
    what it last saw."""
    data = os.path.join(work, "cancel")
    config = os.path.join(work, "cancel.json")
    small_config(config, seed=1, seeds=3, timesteps=163840)
    log = open(os.path.join(work, "controller3.log"), "w")
    p = subprocess.Popen([gwrl, "run", "--config", config, "--data", data, "--quiet",
                          "--executor", "slurm", "--slurm-poll", "0.5", "--slurm-array-throttle",
                          "1"], env=env, stdout=log, stderr=subprocess.STDOUT)
    cancelled = {}  # job id -> its state at scancel
    vanished = set()  # cancelled jobs Slurm no longer knows
    try:
        deadline = time.monotonic() + 300
        while not cancelled and time.monotonic() < deadline and p.poll() is None:
            jobs = {st: jid for jid, name, st in our_jobs(env, data)
                    if name.startswith("gwrl-policy-")}
            # As soon as one runs: the job may end before the signal reaches it, or never
            # get the signal; either way the stage must fail. The pending one first, so
            # that it has not started by then.
            if "RUNNING" in jobs and "PENDING" in jobs:
                for st in ("PENDING", "RUNNING"):
                    r = subprocess.run(["scancel", jobs[st]], env=env, capture_output=True)
                    if r.returncode != 0:
                        fail(f"scancel {jobs[st]} ({st}) failed: {r.stderr}")
                    cancelled[jobs[st]] = st
                    if scontrol_state(env, jobs[st]) is None:
                        vanished.add(jobs[st])
            time.sleep(0.02)
        if not cancelled:
            fail("no running and pending policy jobs to scancel")
        code = p.wait(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    text = open(os.path.join(work, "controller3.log")).read()
    if code != 1:
        fail(f"the controller exited {code}, not 1 (a failed experiment), after scancel of jobs "
             f"{cancelled}:\n{text[-3000:]}")
    stages = db_rows(data, "SELECT key, kind, hash, status, error FROM stages")
    by_hash = {h: (k, s, e) for k, kind, h, s, e in stages}
    failed_keys, notes = set(), []
    for jid, at in cancelled.items():
        sdir = stage_dir_of(data, jid)
        key, status, error = by_hash[sdir[len("policy-"):].removesuffix(".partial")]
        want = f"slurm job {jid} CANCELLED" + \
            (" (removed from the queue before it started)" if jid in vanished else "")
        if status != "failed" or want not in error:
            fail(f"{key} (job {jid}, {at} at scancel): status {status}, error {error!r}: "
                 f"expected failed with {want!r}")
        failed_keys.add(key)
        # cancelled: it got the SIGTERM; done: the signal was lost and it sealed its
        # outputs after the cancel; none: killed before it wrote a status, or never ran.
        try:
            with open(os.path.join(data, "cache", sdir, ".job", "status.json")) as f:
                job_status = json.load(f)["status"]
        except FileNotFoundError:
            job_status = "none"
        notes.append(f"job {jid} ({at}, {key}, its status file: {job_status}) failed with "
                     f"\"{error}\"")
    blocked = {"eval/" + k[len("policy/"):] for k in failed_keys} | {"report"}
    for k, kind, h, s, e in stages:
        want = "failed" if k in failed_keys else "blocked" if k in blocked else "done"
        if s != want:
            fail(f"{k}: {s} ({e}), expected {want}")
    # The three policies went out as one throttled array, each stage its own task.
    policy_jobs = sorted(ids[0] for d, ids in submissions(data).items() if d.startswith("policy-"))
    if len(policy_jobs) != 3 or len({j.split("_")[0] for j in policy_jobs}) != 1 or \
            any("_" not in j for j in policy_jobs):
        fail(f"expected the 3 policies as tasks of one job array, got jobs {policy_jobs}")
    print(f"scancel: {'; '.join(notes)}; {sum(1 for s in stages if s[3] == 'done')} other stages "
          "done, their evals and the report blocked")


def start_controller(gwrl, env, work, name, seed, timesteps, *flags):
    config = os.path.join(work, name + ".json")
    small_config(config, seed=seed, seeds=1, timesteps=timesteps)
    data = os.path.join(work, name)
    log = open(os.path.join(work, name + ".log"), "w")
    p = subprocess.Popen([gwrl, "run", "--config", config, "--data", data, "--quiet",
                          "--executor", "slurm", "--slurm-poll", "0.5", *flags],
                         env=env, stdout=log, stderr=subprocess.STDOUT)
    return p, data, os.path.join(work, name + ".log")


def check_time_limits(gwrl, env, work):
    """Real time limits (--time=1, Slurm's shortest), two experiments side by side:
    - "requeue": --signal=B:USR1@50 --requeue. Slurm may send the USR1 up to a minute early
      (it checks limits about every 30 s), with a 1-minute limit as soon as the job starts,
      before the policy's first checkpoint; so the job starts with a 10-minute limit that
      the test lowers to 1 minute once the policy is past a checkpoint. The USR1 then comes
      at Slurm's next check; the policy checkpoints its iteration, stops, requeues its job;
      the test lets the requeued job start 2 s later with 10 minutes again (Slurm would hold
      it back 121 s), and its next run resumes from the checkpoint.
    - "timeout": no requeue (--slurm-requeue-before 0): the job is ended at its limit and
      its stage fails with Slurm's TIMEOUT; its eval and the report are blocked."""
    t0 = time.monotonic()
    # 12M steps: about 60 s on a quiet 2-core machine (4M ran 21 s there and finished before
    # Slurm's next limit check), so after the limit is lowered at 15-30% the job still runs
    # for more than Slurm's 30 s check interval.
    pa, data_a, log_a = start_controller(gwrl, env, work, "requeue", 2, 12_000_000,
                                         "--slurm-stage", "policy:time=10",
                                         "--slurm-requeue-before", "50")
    pb, data_b, log_b = start_controller(gwrl, env, work, "timeout", 3, 50_000_000,
                                         "--slurm-stage", "policy:time=1",
                                         "--slurm-requeue-before", "0")
    try:
        job = None

        def past_checkpoint():
            nonlocal job
            for jid, name, state in our_jobs(env, data_a):
                if name.startswith("gwrl-policy-") and state == "RUNNING" and \
                        0.15 <= progress(data_a, jid) < 0.3:
                    job = jid
                    return True
            return False
        wait_until(past_checkpoint, "the policy to pass its first checkpoint", 150, pa, log_a)
        subprocess.run(["scontrol", "update", f"JobId={job}", "TimeLimit=1"], env=env,
                       check=True, capture_output=True)

        def requeued():
            nonlocal job
            for jid, name, state in our_jobs(env, data_a):
                d = stage_dir_of(data_a, jid) if name.startswith("gwrl-policy-") else None
                if d:
                    try:
                        with open(os.path.join(data_a, "cache", d, ".job", "status.json")) as f:
                            if json.load(f)["status"] == "requeued" and state == "PENDING":
                                job = jid
                                return True
                    except (OSError, ValueError, KeyError):
                        pass
            return False
        wait_until(requeued, "the policy's job to be requeued before its time limit", 150, pa,
                   log_a)
        # Not "now": slurmd refuses a launch whose credential is from the second in which
        # the job's last run was revoked ("Job credential revoked"), and the job fails.
        subprocess.run(["scontrol", "update", f"JobId={job}", "StartTime=now+2", "TimeLimit=10"],
                       env=env, check=True, capture_output=True)
        code_a = pa.wait(timeout=480)
        code_b = pb.wait(timeout=300)
    finally:
        for p in (pa, pb):
            if p.poll() is None:
                p.kill()
                p.wait()
    if code_a != 0:
        fail(f"the requeue controller exited {code_a}:\n{open(log_a).read()[-3000:]}")
    stage_dir = os.path.join(data_a, "cache", stage_dir_of(data_a, job))
    with open(os.path.join(stage_dir, "train.json")) as f:
        train = json.load(f)
    with open(os.path.join(stage_dir, ".job", "submissions")) as f:
        subs = f.read().split()
    if not train.get("resumed"):
        fail(f"the requeued policy did not resume from its checkpoint: {train}")
    if len(subs) != 2 or subs[0] != job:
        fail(f"expected the one submission of job {job}, got {subs}")
    if code_b != 1:
        fail(f"the timeout controller exited {code_b}, not 1:\n{open(log_b).read()[-3000:]}")
    stages = db_rows(data_b, "SELECT key, status, error FROM stages")
    for k, st, e in stages:
        want = "failed" if k.startswith("policy/") else \
            "blocked" if k.startswith("eval/") or k == "report" else "done"
        if st != want or (want == "failed" and "TIMEOUT" not in e):
            fail(f"timeout: {k}: {st} ({e}), expected {want}" +
                 (" with Slurm's TIMEOUT" if want == "failed" else ""))
    error = next(e for k, st, e in stages if k.startswith("policy/"))
    print(f"time limits: job {job} got USR1 before its 1-minute limit, requeued itself and "
          f"resumed from its checkpoint ({train.get('timesteps')} timesteps, one submission); "
          f"the other policy failed with \"{error}\"; {time.monotonic() - t0:.0f} s")


class Server:
    """`gwrl serve --port 0` on `data`, stopped by pid (TERM, then KILL) on exit."""

    def __init__(self, gwrl, env, data, log_path):
        self.log_path = log_path
        self.log = open(log_path, "a")
        self.p = subprocess.Popen([gwrl, "serve", "--port", "0", "--data", data, "--jobs", "2"],
                                  env=env, stdout=subprocess.PIPE, stderr=self.log, text=True)
        line = self.p.stdout.readline()  # "gwrl: serving http://127.0.0.1:PORT/ on ..."
        m = re.search(r"serving (http://[^ ]+/) ", line)
        if not m:
            self.stop()
            fail(f"gwrl serve did not start: {line!r}\n{open(log_path).read()[-2000:]}")
        self.base = m.group(1).rstrip("/")

    def api(self, path, body=None, method=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method or
                                     ("POST" if data is not None else "GET"),
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status, json.load(r)
        except urllib.error.HTTPError as e:
            return e.code, json.load(e)

    def stop(self):
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self.p.stdout.close()
        self.log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def scontrol_state(env, job):
    r = subprocess.run(["scontrol", "show", "job", job], env=env, capture_output=True, text=True)
    m = re.search(r"JobState=(\S+)", r.stdout)
    return m.group(1) if m else None


def check_serve_cancel(gwrl, env, work):
    t0 = time.monotonic()
    # Without Slurm's tools in PATH the server neither offers the choice nor takes it.
    no_slurm = dict(env, PATH=os.path.join(work, "empty-path"))
    os.makedirs(no_slurm["PATH"])
    with Server(gwrl, no_slurm, os.path.join(work, "serve-local"), os.path.join(work, "serve0.log")) as srv:
        _, options = srv.api("/api/options")
        if options["executor"]["slurm"] is not False:
            fail(f"a server without sbatch in PATH offers slurm: {options['executor']}")
        code, err = srv.api("/api/experiments", {"config": {**json.load(open(os.path.join(work, "cancel.json"))),
                                                            "executor": {"kind": "slurm"}}})
        if code != 400 or err.get("field") != "config.executor.kind":
            fail(f"a slurm experiment on a server without sbatch: {code} {err}")
        _, listed = srv.api("/api/experiments")
        if listed["experiments"]:
            fail(f"the refused experiment was stored: {listed}")

    data = os.path.join(work, "serve")
    config = os.path.join(work, "serve.json")
    small_config(config, seed=4, seeds=1, timesteps=20_000_000)
    with open(config) as f:
        cfg = json.load(f)
    cfg["executor"] = {"kind": "slurm", "poll_seconds": 0.5}
    log_path = os.path.join(work, "serve.log")
    srv = Server(gwrl, env, data, log_path)
    try:
        _, options = srv.api("/api/options")
        ex = options["executor"]
        if ex["slurm"] is not True or ex["default"] != {"kind": "local"} or \
                not any(s["name"] == "partition" for s in ex["settings"]):
            fail(f"/api/options does not offer the slurm executor: {ex}")
        code, created = srv.api("/api/experiments", {"config": cfg})
        if code != 201:
            fail(f"launching a slurm experiment: {code} {created}")
        eid = created["id"]
        if created["executor"] != cfg["executor"]:
            fail(f"the experiment's executor block: {created['executor']}")

        def running_policy():
            _, st = srv.api(f"/api/experiments/{eid}/stages")
            for s in st["stages"]:
                if s["kind"] == "policy" and s["status"] == "running" and \
                        (s["job"] or "").endswith(" RUNNING") and progress(data, s["job"].split()[1]) > 0:
                    return s
            return None
        wait_until(running_policy, "the policy's job to run (launched through the API)", 200, srv.p)
        stage = running_policy()
        job = stage["job"].split()[1]
        if scontrol_state(env, job) != "RUNNING":
            fail(f"job {job}: scontrol says {scontrol_state(env, job)}")

        # Stopped while the job runs (the job runs on), started again: it re-attaches.
        srv.stop()
        if scontrol_state(env, job) != "RUNNING":
            fail(f"job {job} did not run on after the server stopped: {scontrol_state(env, job)}")
        srv = Server(gwrl, env, data, log_path)

        def reattached():
            if f"re-attached to slurm job {job}" not in open(log_path).read():
                return False
            _, st = srv.api(f"/api/experiments/{eid}/stages")
            s = next(s for s in st["stages"] if s["id"] == stage["id"])
            return s["status"] == "running" and s["job"] == f"slurm {job} RUNNING"
        wait_until(reattached, f"the restarted server to re-attach to job {job}", 60, srv.p)

        code, after = srv.api(f"/api/experiments/{eid}/cancel", {})
        if code != 200:
            fail(f"cancel through the API: {code} {after}")

        def ended():
            _, e = srv.api(f"/api/experiments/{eid}")
            return e["status"] == "cancelled" and scontrol_state(env, job) == "CANCELLED"
        wait_until(ended, f"the experiment cancelled and job {job} CANCELLED", 60, srv.p)
        _, st = srv.api(f"/api/experiments/{eid}/stages")
        s = next(s for s in st["stages"] if s["id"] == stage["id"])
        if s["status"] != "cancelled" or s["job"] != f"slurm {job} CANCELLED":
            fail(f"the cancelled stage reads {s['status']} / {s['job']}")
        live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING", "COMPLETING")]
        if live:
            fail(f"jobs left after the cancel: {live}")
        subs = submissions(data)
        if [d for d, ids in subs.items() if d.startswith("policy-") and len(ids) != 1]:
            fail(f"the policy was submitted again after the restart: {subs}")
    finally:
        srv.stop()
    print(f"serve: launched with the slurm executor through the API; the restarted server "
          f"re-attached to job {job}; cancel through the API: Slurm says CANCELLED, the stage "
          f"and experiment read cancelled; {time.monotonic() - t0:.0f} s")


def check_form_launch(gwrl, env, work, node, chromium):
    """The dashboard's launch form in headless Chromium (tests/e2e/launch_slurm.mjs) on a
    server that found sbatch: the executor block as /api/options lists it, a value out of
    range refused by its field, the tiny experiment launched as Slurm jobs, the running
    stage shown with its job; then cancelled through the API, nothing left queued."""
    t0 = time.monotonic()
    data = os.path.join(work, "form")
    srv = Server(gwrl, env, data, os.path.join(work, "form.log"))
    try:
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e", "launch_slurm.mjs")
        r = subprocess.run([node, "--experimental-websocket", script, srv.base], env=dict(env, CHROMIUM=chromium),
                           capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            fail(f"the launch form with slurm (exit {r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}")
        shown = json.loads(r.stdout.strip().splitlines()[-1])
        eid, job = shown["id"], shown["job"].split()[1]
        _, e = srv.api(f"/api/experiments/{eid}")
        if e["executor"] != {"kind": "slurm", "poll_seconds": 0.5}:
            fail(f"the form's experiment has executor {e['executor']}")
        if job not in [j[0] for j in our_jobs(env, data)]:
            fail(f"job {job}, shown on the experiment page, is not this data directory's in squeue")
        code, after = srv.api(f"/api/experiments/{eid}/cancel", {})
        if code != 200:
            fail(f"cancel through the API: {code} {after}")

        def ended():
            _, e = srv.api(f"/api/experiments/{eid}")
            live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING", "COMPLETING")]
            return e["status"] == "cancelled" and not live
        wait_until(ended, "the form's experiment cancelled with no job left", 60, srv.p)
    finally:
        srv.stop()
    print(f"form: \"Where stages run\" offered with the executor table's fields; "
          f"\"{shown['refused']}\" by a bad poll_seconds; launched as Slurm jobs, the page showed "
          f"\"{shown['job']}\"; cancelled; {time.monotonic() - t0:.0f} s")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gwrl", required=True)
    ap.add_argument("--keep", action="store_true", help="keep the cluster and data directories")
    ap.add_argument("--node", help="node, for the launch form's check in headless Chromium")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    args = ap.parse_args()
    gwrl = os.path.abspath(args.gwrl)
    # A stop by signal (ctest's interrupt, a shell's TERM) runs the finally blocks below too,
    # which stop the daemons and remove the temporary directories.
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, lambda signum, frame: sys.exit(128 + signum))
    try:
        c = cluster.Cluster(keep=args.keep)
    except cluster.Unavailable as e:
        print("SKIP:", e)
        return 77
    work = tempfile.mkdtemp(prefix="gwrl-slurmtest-")
    try:
        with c:
            env = c.env()
            try:
                check_kill_and_resume(gwrl, env, work)
                check_scancel(gwrl, env, work)
                check_serve_cancel(gwrl, env, work)
                if args.node and os.path.exists(args.chromium):
                    check_form_launch(gwrl, env, work, args.node, args.chromium)
                else:
                    print("form: not checked (needs --node and chromium, as the browser test does)")
                check_time_limits(gwrl, env, work)
            except AssertionError as e:
                print("FAIL:", e)
                print(c.logs()[-4000:])
                return 1
            print("OK")
            return 0
    finally:
        if args.keep:
            print("kept", work, c.dir)
        else:
            cluster.remove_tree(work)


if __name__ == "__main__":
    sys.exit(main())
