#!/usr/bin/python3
# How much of each Simple Shapes attribute a VAE latent holds: a 2-layer MLP (256 units,
# Adam 1e-3, 6 000 steps of batch 256) trained on the frozen posterior means of the first
# --labels training items, scored on the held-out items (docs/results.md, "The VAE" and
# "The low regime"). It bounds what a GW trained on that many pairs can read by supervision.
# Usage: /usr/bin/python3 bench/probe_latent.py DATASET/data.gwds VAE/latents.bin [--labels N]
import argparse

import torch

from gwrl_files import read_dataset_attrs, read_latents


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dataset")
    p.add_argument("latents")
    p.add_argument("--labels", type=int, default=0, help="labelled training items (0: all)")
    p.add_argument("--steps", type=int, default=6000)
    args = p.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    attrs, train = read_dataset_attrs(args.dataset)
    attrs, z = torch.tensor(attrs), torch.tensor(read_latents(args.latents))
    if z.shape[0] != attrs.shape[0] or attrs.shape[1] != 11:
        raise SystemExit("expected the Simple Shapes latents of this dataset (11 attributes)")
    labelled = min(train, args.labels) if args.labels > 0 else train
    net = torch.nn.Sequential(torch.nn.Linear(z.shape[1], 256), torch.nn.ReLU(),
                              torch.nn.Linear(256, 256), torch.nn.ReLU(), torch.nn.Linear(256, 11))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    for _ in range(args.steps):
        i = torch.randint(0, labelled, (256,))
        out = net(z[i])
        loss = torch.nn.functional.cross_entropy(out[:, :3], attrs[i, :3].argmax(1)) + \
            ((out[:, 3:] - attrs[i, 3:]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        out, a = net(z[train:]), attrs[train:]
        acc = (out[:, :3].argmax(1) == a[:, :3].argmax(1)).float().mean().item()
        d = torch.atan2(out[:, 7], out[:, 6]) - torch.atan2(a[:, 7], a[:, 6])
        rot = torch.rad2deg(torch.atan2(torch.sin(d), torch.cos(d)).abs()).mean().item()
        x_px = ((out[:, 3] - a[:, 3]).abs() * 9).mean().item()  # x in [-1, 1] spans 18 px
        colour = ((out[:, 8:] - a[:, 8:]).abs() * 127.5).mean().item()
    print(f"labels {labelled}: class acc {acc:.3f}  rotation err {rot:.1f} deg  "
          f"x err {x_px:.2f} px  colour err {colour:.1f}/255")


if __name__ == "__main__":
    main()
