#!/usr/bin/python3
"""SIGKILL `gwrl run --preset smoke` at random moments, resume it each time, and check
that the final results equal an uninterrupted run's and that no stage ran again once the
store recorded it done (docs/security.md, "Faults").

  kill_resume.py --gwrl build/bin/gwrl --kills 5      # ctest
  kill_resume.py --gwrl build/bin/gwrl --kills 50     # tools/faults.sh

The moments are drawn from a seeded generator (--seed) over the reference run's
duration, so a failure is reproducible. Exit 0 on success, 1 with the reason otherwise.
"""
import argparse, os, random, shutil, signal, sqlite3, subprocess, sys, tempfile, time


def run_to_end(gwrl, data, timeout=900):
    t0 = time.monotonic()
    p = subprocess.run([gwrl, "run", "--preset", "smoke", "--data", data, "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    if p.returncode != 0:
        sys.exit(f"FAIL: gwrl run exited {p.returncode}:\n{p.stdout[-3000:]}")
    return time.monotonic() - t0


def results_csv(gwrl, data):
    p = subprocess.run([gwrl, "results", "--experiment", "1", "--format", "csv", "--data", data],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, check=True)
    return p.stdout


def check_no_stage_reran(data):
    """Once a stage has a 'done' run, it has no later run."""
    db = sqlite3.connect(os.path.join(data, "gwrl.db"))
    problems = []
    for stage_id, key in db.execute("SELECT id, key FROM stages"):
        outcomes = [o for (o,) in db.execute(
            "SELECT outcome FROM stage_runs WHERE stage_id=? ORDER BY id", (stage_id,))]
        if "done" in outcomes and outcomes.index("done") != len(outcomes) - 1:
            problems.append(f"{key}: runs {outcomes}")
    status = [s for (s,) in db.execute("SELECT status FROM stages")]
    db.close()
    if any(s != "done" for s in status):
        problems.append(f"stage statuses {sorted(set(status))}")
    return problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gwrl", required=True)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--seed", type=int, default=int(time.time()) % 100000)
    ap.add_argument("--keep", action="store_true", help="keep the data directories")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    work = tempfile.mkdtemp(prefix="gwrl_kill_")
    try:
        ref = os.path.join(work, "reference")
        ref_seconds = run_to_end(args.gwrl, ref)
        expected = results_csv(args.gwrl, ref)
        if not expected.strip():
            sys.exit("FAIL: the reference run produced no results")
        data = os.path.join(work, "killed")
        kills = 0
        moments = []
        while kills < args.kills:
            delay = rng.uniform(0.05, max(0.5, ref_seconds * 0.9))
            p = subprocess.Popen([args.gwrl, "run", "--preset", "smoke", "--data", data, "--quiet"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                p.wait(timeout=delay)
                # It finished before the kill: start over so every kill lands mid-run.
                shutil.rmtree(data)
                continue
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGKILL)
                p.wait()
            kills += 1
            moments.append(round(delay, 2))
        run_to_end(args.gwrl, data)
        got = results_csv(args.gwrl, data)
        problems = check_no_stage_reran(data)
        if got != expected:
            problems.append("results differ from the uninterrupted run's:\n--- expected\n" +
                            expected[:2000] + "\n--- got\n" + got[:2000])
        print(f"seed {args.seed}: reference run {ref_seconds:.1f} s; {kills} SIGKILLs at {moments} s; "
              f"{len(expected.splitlines()) - 1} result rows")
        if problems:
            print("FAIL:\n" + "\n".join(problems))
            return 1
        print("OK: resumed results identical; no finished stage ran again")
        return 0
    finally:
        if args.keep:
            print("data kept in", work)
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
