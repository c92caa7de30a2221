#!/usr/bin/python3
"""The Slurm executor on a real one-node cluster (tests/slurm/cluster.py), three checks:

1. `gwrl run --preset smoke --executor slurm` gives the local executor's result rows, row
   for row, although its controller is SIGKILLed mid-run and started again: the second
   controller re-attaches to the jobs still queued or running (by job name and comment)
   and submits no stage twice; no stage finished before the kill runs again.
2. One job of a small experiment is `scancel`led while it runs: its stage fails with
   Slurm's state (CANCELLED), its dependents are blocked, every other stage finishes.
3. The daemons are stopped by pid whatever happens; skipped (exit 77) only when munged,
   slurmctld or slurmd is not installed.

  slurm_test.py --gwrl build/bin/gwrl [--keep]
"""
import argparse, json, os, shutil, signal, sqlite3, subprocess, sys, tempfile, time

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
    p = subprocess.run(["squeue", "--me", "--states=all", "-h", "-o", "%i|%j|%T|%k"], env=env,
                       capture_output=True, text=True)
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


def progress(data, job_name):
    """The progress a stage's job last reported (0 before its first report)."""
    p = os.path.join(data, "cache", job_name[len("gwrl-"):] + ".partial", ".job", "progress")
    try:
        with open(p) as f:
            return float(f.read() or 0)
    except (OSError, ValueError):
        return 0.0


def wait_until(cond, what, timeout, proc=None):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return
        if proc is not None and proc.poll() is not None:
            fail(f"the controller exited ({proc.returncode}) while waiting for {what}")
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
            done = db_rows(data, "SELECT count(*) FROM stages WHERE status='done'")[0][0]
            live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING")]
            return done >= 4 and live
        wait_until(mid_run, "4 stages done and a job queued", 400, p)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    done_before = {k for (k,) in db_rows(data, "SELECT key FROM stages WHERE status='done'")}
    live = [j for j in our_jobs(env, data) if j[2] in ("RUNNING", "PENDING")]
    before = submissions(data)

    log2_path = os.path.join(work, "controller2.log")
    with open(log2_path, "w") as log2:
        r = subprocess.run(cmd, env=env, stdout=log2, stderr=subprocess.STDOUT, timeout=600)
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
    statuses = {s for (s,) in db_rows(data, "SELECT status FROM stages")}
    if statuses != {"done"}:
        fail(f"stage statuses after the resume: {statuses}")
    rows = len(expected.splitlines()) - 1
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
    data = os.path.join(work, "cancel")
    config = os.path.join(work, "cancel.json")
    small_config(config, seed=1, seeds=3, timesteps=163840)
    log = open(os.path.join(work, "controller3.log"), "w")
    p = subprocess.Popen([gwrl, "run", "--config", config, "--data", data, "--quiet",
                          "--executor", "slurm", "--slurm-poll", "0.5"],
                         env=env, stdout=log, stderr=subprocess.STDOUT)
    cancelled = None
    try:
        deadline = time.monotonic() + 300
        while cancelled is None and time.monotonic() < deadline and p.poll() is None:
            for jid, name, state in our_jobs(env, data):
                # Early in its run, so that it cannot end before the signal reaches it.
                if name.startswith("gwrl-policy-") and state == "RUNNING" and \
                        progress(data, name) < 0.5:
                    r = subprocess.run(["scancel", jid], env=env, capture_output=True, text=True)
                    if r.returncode == 0:
                        cancelled = (jid, name)
                        break
            time.sleep(0.1)
        if cancelled is None:
            fail("no running policy job to scancel")
        code = p.wait(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    text = open(os.path.join(work, "controller3.log")).read()
    if code != 1:
        jd = os.path.join(data, "cache", cancelled[1][len("gwrl-"):], ".job")
        job_files = {f: open(os.path.join(jd, f)).read()[-500:] for f in os.listdir(jd)
                     if f in ("status.json", "submissions") or f.startswith("slurm-")}
        fail(f"the controller exited {code}, not 1 (a failed experiment), after scancel of job "
             f"{cancelled}:\n{text[-3000:]}\n{job_files}")
    stages = db_rows(data, "SELECT key, kind, hash, status, error FROM stages")
    by_hash = {h: (k, s, e) for k, kind, h, s, e in stages}
    key, status, error = by_hash[cancelled[1][len("gwrl-policy-"):]]
    if status != "failed" or f"slurm job {cancelled[0]} CANCELLED" not in error:
        fail(f"{key}: status {status}, error {error!r}: expected failed with Slurm's CANCELLED")
    eval_key = "eval/" + key[len("policy/"):]
    for k, kind, h, s, e in stages:
        want = "failed" if k == key else "blocked" if k in (eval_key, "report") else "done"
        if s != want:
            fail(f"{k}: {s} ({e}), expected {want}")
    print(f"scancel: job {cancelled[0]} ({key}) failed with \"{error}\"; "
          f"{sum(1 for s in stages if s[3] == 'done')} other stages done, its eval and the report blocked")


def check_requeue(gwrl, env, work):
    """What Slurm does before a time limit given --signal=B:USR1@N, sent by hand (the limit
    itself is only checked every 30 s or so): the policy stops at its next check, keeps its
    checkpoint, requeues its own job, and the job's next run resumes from the checkpoint."""
    data = os.path.join(work, "requeue")
    config = os.path.join(work, "requeue.json")
    small_config(config, seed=2, seeds=1, timesteps=491520)
    log_path = os.path.join(work, "controller4.log")
    log = open(log_path, "w")
    p = subprocess.Popen([gwrl, "run", "--config", config, "--data", data, "--quiet",
                          "--executor", "slurm", "--slurm-poll", "0.5"],
                         env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        job = None
        deadline = time.monotonic() + 300
        while job is None and time.monotonic() < deadline and p.poll() is None:
            for jid, name, state in our_jobs(env, data):
                # past a checkpoint (every 10%), far from the end
                if name.startswith("gwrl-policy-") and state == "RUNNING" and \
                        0.15 <= progress(data, name) < 0.8:
                    job = (jid, name)
            time.sleep(0.1)
        if job is None:
            fail("the policy job never got past its first checkpoint")
        subprocess.run(["scancel", "--batch", "--signal=USR1", job[0]], env=env, check=True)
        code = p.wait(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    text = open(log_path).read()
    if code != 0:
        fail(f"the controller exited {code} after the requeue:\n{text[-3000:]}")
    stage_dir = os.path.join(data, "cache", job[1][len("gwrl-"):])
    with open(os.path.join(stage_dir, "train.json")) as f:
        train = json.load(f)
    with open(os.path.join(stage_dir, ".job", "submissions")) as f:
        subs = f.read().split()
    if not train.get("resumed"):
        fail(f"the requeued policy did not resume from its checkpoint: {train}")
    if len(subs) != 2 or subs[0] != job[0]:
        fail(f"expected the one submission of job {job[0]}, got {subs}")
    print(f"requeue: job {job[0]} got USR1, requeued itself and resumed from its checkpoint "
          f"(train.json: resumed, {train.get('timesteps')} timesteps), one submission")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gwrl", required=True)
    ap.add_argument("--keep", action="store_true", help="keep the cluster and data directories")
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
                check_requeue(gwrl, env, work)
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
