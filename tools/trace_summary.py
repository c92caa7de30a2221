#!/usr/bin/python3
"""Summarises a `gwrl eval --trace FILE` CSV (rl/episode_trace.h; docs/results.md uses it).

For each trace file:
1. episodes by whether the object was in view at their start, and how they ended
   (success, collision: a final reward <= -9000, the Factory penalty; time limit);
2. steps with the object in view and out of view: the mean absolute difference, per
   dimension, between the code the policy read and the other modality's code of the same
   state (columns other_*, written for a policy on a multimodal model), and the policy's
   mean action on each code (deterministic, before clipping), with its mean magnitude.

  tools/trace_summary.py TRACE.csv [TRACE.csv ...]
"""
import collections, csv, sys


def outcome(last):
    if float(last["reward"]) <= -9000:
        return "collision"
    return "success" if last["terminated"] == "1" else "time limit"


def summarise(path):
    episodes = collections.defaultdict(list)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        episodes[(r["policy"], int(r["episode"]))].append(r)
    print(f"{path}: {len(episodes)} episodes, {len(rows)} steps")
    table = collections.Counter()
    for steps in episodes.values():
        steps.sort(key=lambda r: int(r["step"]))
        start = "in view" if steps[0]["object_visible"] == "1" else "out of view"
        table[(start, outcome(steps[-1]))] += 1
    for start in ("in view", "out of view"):
        n = sum(v for (s, _), v in table.items() if s == start)
        ends = ", ".join(f"{o} {table[(start, o)]}" for o in ("success", "collision", "time limit"))
        print(f"  object {start} at the start: {n} episodes ({ends})")
    dims = [c[len("read_"):] for c in rows[0] if c.startswith("read_")]
    actions = [c[len("mean_action_read_"):] for c in rows[0] if c.startswith("mean_action_read_")]
    has_other = "other_0" in rows[0]
    for flag, label in (("1", "in view"), ("0", "out of view")):
        sel = [r for r in rows if r["object_visible"] == flag]
        if not sel:
            continue
        n = len(sel)
        line = f"  steps with the object {label}: {n}"
        line += "; mean action (magnitude) on the code read " + mean_actions(sel, "read", actions)
        if has_other:
            diff = [sum(abs(float(r[f"read_{d}"]) - float(r[f"other_{d}"])) for r in sel) / n
                    for d in dims]
            line += ", on the other modality's " + mean_actions(sel, "other", actions)
            line += "\n    |read - other| per dimension " + fmt(diff)
        print(line)


def mean_actions(rows, code, actions):
    n = len(rows)
    out = []
    for a in actions:
        values = [float(r[f"mean_action_{code}_{a}"]) for r in rows]
        out.append(f"{sum(values) / n:.2f} ({sum(abs(v) for v in values) / n:.2f})")
    return "[" + ", ".join(out) + "]"


def fmt(values):
    return "[" + ", ".join(f"{v:.2f}" for v in values) + "]"


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for p in sys.argv[1:]:
        summarise(p)
