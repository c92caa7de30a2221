#!/usr/bin/python3
# What a Factory VAE latent holds of the table, by the table's distance from the robot: a
# linear reader (ridge on the standardised posterior means) and a non-linear one (mean of the
# 10 nearest training latents) of the table's position in the robot's frame (m) and of its
# hue (deg), fitted on the training items and scored on the held-out ones, beside the
# training mean (docs/results.md, "What the Factory VAE's latent holds").
# Usage: /usr/bin/python3 bench/factory_probe_by_distance.py DATASET_DIR VAE_DIR  (numpy only)
import argparse

import numpy as np

from gwrl_files import read_dataset_states, read_latents


def errors(pred, truth):
    pos = np.hypot(pred[:, 0] - truth[:, 0], pred[:, 1] - truth[:, 1])
    d = np.arctan2(pred[:, 3], pred[:, 2]) - np.arctan2(truth[:, 3], truth[:, 2])
    return pos, np.degrees(np.abs((d + np.pi) % (2 * np.pi) - np.pi))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("vae")
    args = ap.parse_args()
    s, train = read_dataset_states(args.dataset + "/data.gwds")
    rx, ry, heading, tx, ty, _, hue = s.T  # factory_env.h: the raw state's order
    dx, dy = tx - rx, ty - ry
    ahead = dx * np.cos(heading) + dy * np.sin(heading)
    left = -dx * np.sin(heading) + dy * np.cos(heading)
    y = np.c_[ahead, left, np.cos(2 * np.pi * hue), np.sin(2 * np.pi * hue)]
    z = read_latents(args.vae + "/latents.bin").astype(np.float64)
    if len(z) != len(s):
        raise SystemExit("the latents are not of this dataset")
    z = (z - z[:train].mean(0)) / z[:train].std(0)
    fit, test = np.arange(train), np.arange(train, len(s))
    f = np.c_[z, np.ones(len(z))]
    w = np.linalg.solve(f[fit].T @ f[fit] + 1e-3 * np.eye(f.shape[1]), f[fit].T @ y[fit])
    linear = f[test] @ w
    knn = np.empty_like(linear)
    for b in range(0, len(test), 100):  # [100, train] distances at a time
        part = test[b:b + 100]
        d2 = ((z[part, None, :] - z[None, fit, :]) ** 2).sum(-1)
        knn[b:b + 100] = y[fit][np.argsort(d2, 1)[:, :10]].mean(1)
    const = np.tile(y[fit].mean(0), (len(test), 1))
    rows = [errors(p, y[test]) for p in (linear, knn, const)]
    dist = np.hypot(ahead, left)[test]
    print("table distance m | items | linear: view pos m, hue deg | 10-NN: pos, hue | constant: pos, hue")
    edges = [0, 1.5, 2.5, 3.5, 5, np.inf]
    for lo, hi, in zip(edges[:-1], edges[1:]):
        m = (dist >= lo) & (dist < hi)
        if m.any():
            cells = " | ".join(f"{p[m].mean():.2f}, {h[m].mean():.1f}" for p, h in rows)
            print(f"[{lo:g}, {hi:g}) | {m.sum()} | {cells}")
    print("all | " + str(len(test)) + " | " + " | ".join(f"{p.mean():.2f}, {h.mean():.1f}" for p, h in rows))


if __name__ == "__main__":
    main()
