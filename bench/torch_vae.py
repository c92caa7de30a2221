#!/usr/bin/python3
# PyTorch reference timing for `gwrl bench nn`: the Simple Shapes VAE of docs/design.md section 4
# (the authors' stack) trained with Adam on random 32x32 images, batch 128, CPU, 2 threads.
# Prints one JSON object with the same keys and FLOP convention as the C++ benchmark:
# counted FLOPs = 2 x multiply-adds of every conv / conv-transpose / linear layer per
# forward pass, and 3 x that for a training step (forward + backward); BN, ReLU, sigmoid,
# the loss and the optimiser are not counted.
# Usage: /usr/bin/python3 bench/torch_vae.py [--widths 64,256,1024] [--batch 128] [--threads 2]
import argparse
import json
import resource
import time

import torch
import torch.nn as nn

LATENT = 12
BETA = 0.1


class SimpleShapesVAE(nn.Module):
    def __init__(self, w):
        super().__init__()
        chans = [3, w // 8, w // 4, w // 2, w]
        enc = []
        for cin, cout in zip(chans[:-1], chans[1:]):
            enc += [nn.Conv2d(cin, cout, 4, 2, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU()]
        self.encoder = nn.Sequential(*enc, nn.Flatten())
        self.fc_mu = nn.Linear(w * 4, LATENT)
        self.fc_logvar = nn.Linear(w * 4, LATENT)
        self.decoder = nn.Sequential(
            nn.ConvTranspose2d(LATENT, w, 8, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(),
            nn.ConvTranspose2d(w, w // 2, 4, 2, 1, bias=False), nn.BatchNorm2d(w // 2), nn.ReLU(),
            nn.ConvTranspose2d(w // 2, w // 4, 4, 2, 1, bias=False), nn.BatchNorm2d(w // 4), nn.ReLU(),
            nn.ZeroPad2d((0, 1, 0, 1)), nn.Conv2d(w // 4, 3, 4, 1, 1), nn.Sigmoid())

    def forward(self, x):
        h = self.encoder(x)
        mu, logvar = self.fc_mu(h), self.fc_logvar(h)
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
        return self.decoder(z[:, :, None, None]), mu, logvar


def vae_loss(recon, x, mu, logvar):
    sse = 0.5 * ((recon - x) ** 2).sum(dim=(1, 2, 3))
    kl = -0.5 * (1 + logvar - mu ** 2 - logvar.exp()).sum(dim=1)
    return (sse + BETA * kl).mean()


def forward_macs(w):
    """Multiply-adds per sample of the conv / conv-transpose / linear layers."""
    def conv(cin, cout, k, out_hw):
        return out_hw * out_hw * cout * cin * k * k

    def convt(cin, cout, k, in_hw):
        return in_hw * in_hw * cin * cout * k * k

    return (conv(3, w // 8, 4, 16) + conv(w // 8, w // 4, 4, 8) + conv(w // 4, w // 2, 4, 4)
            + conv(w // 2, w, 4, 2) + 2 * (4 * w * LATENT)
            + convt(LATENT, w, 8, 1) + convt(w, w // 2, 4, 8) + convt(w // 2, w // 4, 4, 16)
            + conv(w // 4, 3, 4, 32))


def bench_width(w, batch, min_seconds, max_steps):
    torch.manual_seed(0)
    model = SimpleShapesVAE(w)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    x = torch.rand(batch, 3, 32, 32)

    def step():
        opt.zero_grad()
        recon, mu, logvar = model(x)
        vae_loss(recon, x, mu, logvar).backward()
        opt.step()

    step()  # warm-up (allocations, first-touch)
    times = []
    start = time.perf_counter()
    while len(times) < max_steps and (len(times) < 2 or time.perf_counter() - start < min_seconds):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    best = min(times)
    flops = 6.0 * forward_macs(w) * batch
    return {"vae_ss_w%d_train_samples_per_s" % w: batch / best,
            "vae_ss_w%d_train_gflops" % w: flops / best / 1e9,
            "vae_ss_w%d_train_steps_timed" % w: len(times)}


def gemm_gflops(n=1024, reps=5):
    a, b = torch.randn(n, n), torch.randn(n, n)
    torch.mm(a, b)
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        torch.mm(a, b)
        best = min(best, time.perf_counter() - t0)
    return 2.0 * n ** 3 / best / 1e9


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--widths", default="64,256,1024")
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--min-seconds", type=float, default=10.0)
    p.add_argument("--max-steps", type=int, default=20)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    out = {"impl": "pytorch", "torch_version": torch.__version__, "threads": args.threads,
           "batch": args.batch, "gemm_gflops": gemm_gflops()}
    for w in [int(s) for s in args.widths.split(",") if s]:
        out.update(bench_width(w, args.batch, args.min_seconds, args.max_steps))
    out["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
