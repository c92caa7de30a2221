#!/usr/bin/python3
"""Disk faults against `gwrl run --preset smoke` (docs/security.md, "Faults").

full-disk: the data directory on a small tmpfs (mounted here; needs root, else exit 77),
  once so that a stage's files do not fit ("stage"), once with the stage cache elsewhere
  so that only the SQLite store fills it ("store"). The run must stop with a clear
  error, the store must still open (integrity_check ok) with every row it had, and once
  the tmpfs is made larger the same command must finish with the reference results and
  without running a finished stage again.
cache: after a finished run, a file in a cached stage directory is truncated and another
  changed; a new experiment with the same config must see that the files no longer match
  their manifest's sha256, recompute those stages (not reuse them) and get the same results.
"""
import argparse, json, os, shutil, sqlite3, subprocess, sys, tempfile

from kill_resume import check_no_stage_reran, results_csv, run_to_end


def gwrl_run(gwrl, data, extra=()):
    return subprocess.run([gwrl, "run", "--preset", "smoke", "--data", data, "--quiet", *extra],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=900)


def mount_tmpfs(path, size):
    os.makedirs(path, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", path],
                       capture_output=True, text=True)
    return r.returncode == 0


def store_rows(db_path):
    db = sqlite3.connect(db_path)
    ok = db.execute("PRAGMA integrity_check").fetchone()[0]
    rows = {t: db.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
            for t in ("experiments", "stages", "stage_runs", "metrics", "artifacts", "results")}
    done = {k for (k,) in db.execute("SELECT key FROM stages WHERE status='done'")}
    db.close()
    return ok, rows, done


def full_disk(gwrl, work, expected, which, size, problems):
    mnt = os.path.join(work, f"tmpfs-{which}")
    if not mount_tmpfs(mnt, size):
        return None
    try:
        data = os.path.join(mnt, "data")
        os.makedirs(data)
        if which == "store":  # stage outputs elsewhere: only gwrl.db and its WAL fill the tmpfs
            cache = os.path.join(work, f"cache-{which}")
            os.makedirs(cache)
            os.symlink(cache, os.path.join(data, "cache"))
        r = gwrl_run(gwrl, data)
        if r.returncode == 0:
            problems.append(f"{which}: the run finished on a {size} disk; make it smaller")
            return False
        text = r.stdout
        clear = any(s in text.lower() for s in ("no space left", "disk is full", "disk full"))
        if not clear:
            problems.append(f"{which}: no clear full-disk error in the output:\n{text[-1500:]}")
        try:
            ok, before, done_before = store_rows(os.path.join(data, "gwrl.db"))
        except sqlite3.Error as e:
            problems.append(f"{which}: the store does not open after the full disk: {e}")
            return False
        if ok != "ok":
            problems.append(f"{which}: integrity_check says {ok}")
        # Space is back: the same command resumes and finishes.
        subprocess.run(["mount", "-o", "remount,size=256m", mnt], check=True)
        ok2, after, _ = store_rows(os.path.join(data, "gwrl.db"))
        for table, n in before.items():
            if after[table] < n:
                problems.append(f"{which}: {table} lost rows ({n} -> {after[table]})")
        r2 = gwrl_run(gwrl, data)
        if r2.returncode != 0:
            problems.append(f"{which}: the resumed run failed:\n{r2.stdout[-1500:]}")
            return False
        got = results_csv(gwrl, data)
        if got != expected:
            problems.append(f"{which}: resumed results differ from the reference")
        problems.extend(f"{which}: {p}" for p in check_no_stage_reran(data))
        line = [l for l in text.splitlines() if "space" in l.lower() or "full" in l.lower()]
        print(f"full disk ({which}, tmpfs {size}): exit {r.returncode}; "
              f"{len(done_before)} stages done before; rows kept {before}; "
              f"error: {line[0][:160] if line else '?'}")
        return True
    finally:
        subprocess.run(["umount", "-l", mnt], capture_output=True)


def corrupted_cache(gwrl, work, expected, problems):
    data = os.path.join(work, "cache-test")
    run_to_end(gwrl, data)
    cache = os.path.join(data, "cache")
    victims = []
    for d in sorted(os.listdir(cache)):
        m = os.path.join(cache, d, "manifest.json")
        if not os.path.exists(m):
            continue
        files = [f for f in json.load(open(m))["files"] if f["size"] > 16]
        if files and len(victims) < 2:
            victims.append((d, files[0]["name"]))
    if len(victims) < 2:
        problems.append("cache: fewer than two cached stages to damage")
        return
    (d0, f0), (d1, f1) = victims
    p0 = os.path.join(cache, d0, f0)
    os.truncate(p0, os.path.getsize(p0) // 2)  # truncated
    p1 = os.path.join(cache, d1, f1)
    with open(p1, "r+b") as f:  # same size, one byte changed
        f.seek(os.path.getsize(p1) // 2)
        b = f.read(1)
        f.seek(-1, 1)
        f.write(bytes([b[0] ^ 0xFF]))
    r = gwrl_run(gwrl, data, ["--new"])
    if r.returncode != 0:
        problems.append(f"cache: the run over damaged cache entries failed:\n{r.stdout[-1500:]}")
        return
    for d in (d0, d1):
        if f"{d} does not match its manifest" not in r.stdout:
            problems.append(f"cache: the damage to {d} was not reported")
    db = sqlite3.connect(os.path.join(data, "gwrl.db"))
    reused = {k: c for k, c in db.execute("SELECT key, cached FROM stages WHERE experiment_id=2")}
    dirs = {k: dr for k, dr in db.execute("SELECT key, dir FROM stages WHERE experiment_id=2")}
    db.close()
    for d in (d0, d1):
        keys = [k for k, dr in dirs.items() if dr.endswith(d)]
        if not keys or any(reused[k] for k in keys):
            problems.append(f"cache: {d} was reused despite the damage ({keys})")
    got = subprocess.run([gwrl, "results", "--experiment", "2", "--format", "csv", "--data", data],
                         stdout=subprocess.PIPE, text=True, check=True).stdout
    if got != expected:
        problems.append("cache: results after recomputing differ from the reference")
    print(f"corrupted cache: truncated {d0}/{f0}, changed a byte of {d1}/{f1}: both detected "
          f"and recomputed; {sum(1 for c in reused.values() if c)} other stages reused")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gwrl", required=True)
    ap.add_argument("--stage-disk", default="1200k", help="tmpfs size where a stage's files do not fit")
    ap.add_argument("--store-disk", default="160k", help="tmpfs size the store outgrows")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="gwrl_disk_")
    problems = []
    try:
        ref = os.path.join(work, "reference")
        run_to_end(args.gwrl, ref)
        expected = results_csv(args.gwrl, ref)
        corrupted_cache(args.gwrl, work, expected, problems)
        skipped = False
        for which, size in (("stage", args.stage_disk), ("store", args.store_disk)):
            if full_disk(args.gwrl, work, expected, which, size, problems) is None:
                print(f"full disk ({which}): cannot mount a tmpfs here (not root?); skipped")
                skipped = True
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if problems:
        print("FAIL:\n" + "\n".join(problems))
        return 1
    return 77 if skipped else 0


if __name__ == "__main__":
    sys.exit(main())
