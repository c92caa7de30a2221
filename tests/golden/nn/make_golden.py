#!/usr/bin/python3
# Writes the PyTorch golden values that tests/nn/golden_test.cpp checks src/nn against:
# forward outputs and input/weight gradients of conv2d, conv_transpose2d, batch norm,
# linear and the CLIP loss, and five optimiser steps (Adam, AdamW, RMSprop as SB3's A2C
# uses it) on a small 2-layer net. Run with Debian's torch: /usr/bin/python3 make_golden.py
#
# File format (golden.txt, plain text, one tensor per two lines):
#   line 1: <name> <rank> <dim0> ... <dim{rank-1}>     (rank 0 = scalar)
#   line 2: the numel() values, row-major, space separated, "%.9g"
# Lines starting with '#' are comments. Names are "<case>.<tensor>". Gradients of a layer
# are those of L = sum(y * gy) for the fixed upstream gradient <case>.gy.
import os
import torch
import torch.nn.functional as F

torch.manual_seed(1234)
torch.set_num_threads(1)
torch.set_default_dtype(torch.float64)  # compute goldens in double, store as float

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden.txt")
lines = ["# gwrl nn golden values v1, written by make_golden.py (torch %s)" % torch.__version__]


def put(name, t):
    t = torch.as_tensor(t).detach().to(torch.float64).contiguous()
    shape = list(t.shape)
    lines.append(" ".join([name, str(len(shape))] + [str(d) for d in shape]))
    lines.append(" ".join("%.9g" % v for v in t.reshape(-1).tolist()))


def leaf(*shape, scale=1.0):
    # Round to float32 first so C++ (float) reads exactly the inputs torch used.
    return (torch.randn(*shape) * scale).float().double().requires_grad_(True)


def layer_case(name, fn, inputs, extra=None):
    """Runs y = fn(*inputs), L = sum(y * gy); stores inputs, y, gy, input gradients."""
    y = fn(*inputs)
    gy = torch.randn(y.shape).float().double()
    (y * gy).sum().backward()
    for key, t in inputs_named(inputs, extra):
        put("%s.%s" % (name, key), t)
    put(name + ".y", y)
    put(name + ".gy", gy)
    for key, t in inputs_named(inputs, extra):
        if t.requires_grad:
            put("%s.g%s" % (name, key), t.grad)


def inputs_named(inputs, names):
    return list(zip(names, inputs))


# ---- conv2d: weights [out, in, k, k] -------------------------------------------------
x, w = leaf(2, 3, 8, 8), leaf(4, 3, 4, 4, scale=0.3)
layer_case("conv2d_k4s2p1_nobias", lambda x, w: F.conv2d(x, w, None, stride=2, padding=1),
           [x, w], ["x", "w"])
x, w, b = leaf(2, 3, 6, 6), leaf(5, 3, 3, 3, scale=0.3), leaf(5)
layer_case("conv2d_k3s1p1_bias", lambda x, w, b: F.conv2d(x, w, b, stride=1, padding=1),
           [x, w, b], ["x", "w", "b"])
# The VAE's last layer: k4 s1 p1 on the 33x33 zero-padded map (here 7x7 -> 6x6).
x, w, b = leaf(2, 4, 7, 7), leaf(3, 4, 4, 4, scale=0.3), leaf(3)
layer_case("conv2d_k4s1p1_bias", lambda x, w, b: F.conv2d(x, w, b, stride=1, padding=1),
           [x, w, b], ["x", "w", "b"])

# ---- conv_transpose2d: weights [in, out, k, k] ---------------------------------------
x, w, b = leaf(2, 3, 1, 1), leaf(3, 2, 8, 8, scale=0.3), leaf(2)
layer_case("convt_k8s1_from1x1", lambda x, w, b: F.conv_transpose2d(x, w, b, stride=1),
           [x, w, b], ["x", "w", "b"])
x, w = leaf(2, 4, 4, 4), leaf(4, 3, 4, 4, scale=0.3)
layer_case("convt_k4s2p1_nobias",
           lambda x, w: F.conv_transpose2d(x, w, None, stride=2, padding=1), [x, w], ["x", "w"])
x, w, b = leaf(2, 3, 4, 4), leaf(3, 2, 3, 3, scale=0.3), leaf(2)
layer_case("convt_k3s2p1op1_bias",
           lambda x, w, b: F.conv_transpose2d(x, w, b, stride=2, padding=1, output_padding=1),
           [x, w, b], ["x", "w", "b"])

# ---- linear: w [out, in] -------------------------------------------------------------
x, w, b = leaf(4, 7), leaf(5, 7, scale=0.4), leaf(5)
layer_case("linear", lambda x, w, b: F.linear(x, w, b), [x, w, b], ["x", "w", "b"])


# ---- batch norm (momentum 0.1, eps 1e-5, biased variance for normalising, unbiased for
# the running variance, as torch) ------------------------------------------------------
def batch_norm_case(name, xshape, training):
    c = xshape[1]
    # A non-zero mean so the running-mean update is visible.
    x = (2.0 * torch.randn(*xshape) + 0.5).float().double().requires_grad_(True)
    gamma = (1.0 + 0.2 * torch.randn(c)).float().double().requires_grad_(True)
    beta = (0.1 * torch.randn(c)).float().double().requires_grad_(True)
    rm = (0.3 * torch.randn(c)).float().double()
    rv = (1.0 + 0.5 * torch.rand(c)).float().double()
    put(name + ".running_mean_in", rm)
    put(name + ".running_var_in", rv)
    rm_new, rv_new = rm.clone(), rv.clone()
    layer_case(name, lambda x, g, b: F.batch_norm(x, rm_new, rv_new, g, b, training=training,
                                                  momentum=0.1, eps=1e-5),
               [x, gamma, beta], ["x", "gamma", "beta"])
    put(name + ".running_mean_out", rm_new)
    put(name + ".running_var_out", rv_new)


batch_norm_case("bn1d_train", (6, 5), True)
batch_norm_case("bn1d_eval", (6, 5), False)
batch_norm_case("bn2d_train", (3, 4, 3, 3), True)
batch_norm_case("bn2d_eval", (3, 4, 3, 3), False)


# ---- CLIP loss: logits = s * normalize(za) normalize(zb)^T, symmetric cross-entropy --
def clip_loss(za, zb, scale):
    logits = scale * F.normalize(za, dim=1) @ F.normalize(zb, dim=1).t()
    labels = torch.arange(za.shape[0])
    return 0.5 * (F.cross_entropy(logits, labels) + F.cross_entropy(logits.t(), labels))


za, zb = leaf(6, 8), leaf(6, 8)
loss = clip_loss(za, zb, 1.0 / 0.07)
loss.backward()
put("clip.za", za)
put("clip.zb", zb)
put("clip.scale", torch.tensor(1.0 / 0.07))
put("clip.loss", loss)
put("clip.gza", za.grad)
put("clip.gzb", zb.grad)


# ---- optimisers on a 2-layer net: y = W2 tanh(W1 x + b1) + b2, L = mean((y - t)^2) ---
def optimiser_case(name, make_opt, steps=5):
    g = torch.Generator().manual_seed(99)
    x = torch.randn(8, 4, generator=g).float().double()
    t = torch.randn(8, 3, generator=g).float().double()
    params = {
        "w1": (0.5 * torch.randn(6, 4, generator=g)).float().double(),
        "b1": (0.1 * torch.randn(6, generator=g)).float().double(),
        "w2": (0.5 * torch.randn(3, 6, generator=g)).float().double(),
        "b2": (0.1 * torch.randn(3, generator=g)).float().double(),
    }
    for p in params.values():
        p.requires_grad_(True)
    put(name + ".x", x)
    put(name + ".t", t)
    for k, p in params.items():
        put("%s.%s.init" % (name, k), p)
    opt = make_opt(list(params.values()))
    for step in range(steps):
        opt.zero_grad()
        y = F.linear(torch.tanh(F.linear(x, params["w1"], params["b1"])), params["w2"],
                     params["b2"])
        loss = ((y - t) ** 2).mean()
        loss.backward()
        put("%s.step%d.loss" % (name, step), loss)
        for k, p in params.items():
            put("%s.step%d.%s.grad" % (name, step, k), p.grad)
        opt.step()
        for k, p in params.items():
            put("%s.step%d.%s.after" % (name, step, k), p)


optimiser_case("adam", lambda ps: torch.optim.Adam(ps, lr=0.05, betas=(0.9, 0.999), eps=1e-5))
optimiser_case("adamw", lambda ps: torch.optim.AdamW(ps, lr=0.05, betas=(0.9, 0.999), eps=1e-8,
                                                     weight_decay=0.1))
optimiser_case("adam_l2", lambda ps: torch.optim.Adam(ps, lr=0.05, eps=1e-8, weight_decay=0.1))
optimiser_case("rmsprop", lambda ps: torch.optim.RMSprop(ps, lr=0.01, alpha=0.99, eps=1e-5,
                                                         weight_decay=0))

# ---- clip_grad_norm_ (global L2 norm over all gradients, as SB3's max_grad_norm 0.5) --
g1, g2 = torch.randn(3, 4).float().double(), torch.randn(5).float().double()
p1, p2 = torch.zeros(3, 4, requires_grad=True), torch.zeros(5, requires_grad=True)
p1.grad, p2.grad = g1.clone(), g2.clone()
total = torch.nn.utils.clip_grad_norm_([p1, p2], max_norm=0.5)
put("clipnorm.g1", g1)
put("clipnorm.g2", g2)
put("clipnorm.total_norm", total)
put("clipnorm.g1_after", p1.grad)
put("clipnorm.g2_after", p2.grad)

with open(OUT, "w") as f:
    f.write("\n".join(lines) + "\n")
print("wrote %s (%d bytes, %d tensors)" % (OUT, os.path.getsize(OUT), (len(lines) - 1) // 2))
