#!/usr/bin/python3
"""Reference images for the Simple Shapes renderer, drawn with matplotlib's Agg backend
the way the authors' dataset code draws them (docs/design.md section 2): a 32x32-pixel figure,
axes covering it with xlim = ylim = (0, 32), black background, one filled patch without
edge, the egg as a Path of four CURVE4 segments.

Run with Debian's matplotlib:  /usr/bin/python3 tests/golden/simple_shapes/make_golden.py
It rewrites states.json and the PNGs next to this script; the C++ test
tests/envs/simple_shapes_render_test.cpp renders the same states and compares."""
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.path import Path  # noqa: E402
from PIL import Image  # noqa: E402

SIZE = 32
HERE = os.path.dirname(os.path.abspath(__file__))

DIAMOND = [(0.5, 0), (1, 0.3), (0.5, 1), (0, 0.3)]
EGG = [(0.5, 0), (0.8, 0), (0.9, 0.1), (0.9, 0.3), (0.9, 0.5), (0.7, 1), (0.5, 1),
       (0.3, 1), (0.1, 0.5), (0.1, 0.3), (0.1, 0.1), (0.2, 0), (0.5, 0)]
TRIANGLE = [(0.5, 1), (0.2, 0), (0.8, 0)]


def place(points, x, y, size, theta):
    """p = (x, y) + size * R(theta) (c - (0.5, 0.5)), R counter-clockwise."""
    c, s = math.cos(theta), math.sin(theta)
    out = []
    for px, py in points:
        dx, dy = px - 0.5, py - 0.5
        out.append((x + size * (c * dx - s * dy), y + size * (s * dx + c * dy)))
    return np.array(out)


def draw(state):
    cls, x, y, size, theta = (state[k] for k in ("class", "x", "y", "size", "theta"))
    color = np.array(state["rgb"], dtype=np.float64) / 255.0
    fig = plt.figure(figsize=(1, 1), dpi=SIZE, facecolor="black")
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_facecolor("black")
    ax.set_xlim(0, SIZE)
    ax.set_ylim(0, SIZE)
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    style = dict(facecolor=color, edgecolor="none", linewidth=0, antialiased=True)
    if cls == 0:
        patch = patches.Polygon(place(DIAMOND, x, y, size, theta), closed=True, **style)
    elif cls == 1:
        codes = [Path.MOVETO] + [Path.CURVE4] * 12
        patch = patches.PathPatch(Path(place(EGG, x, y, size, theta), codes), **style)
    else:
        patch = patches.Polygon(place(TRIANGLE, x, y, size, theta), closed=True, **style)
    ax.add_patch(patch)
    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    plt.close(fig)
    assert rgb.shape == (SIZE, SIZE, 3), rgb.shape
    return rgb


def states():
    rng = np.random.RandomState(20240613)
    out = []
    # The rotation convention: every class at theta = 0 (tip up) and pi/2 (tip left).
    for cls in range(3):
        for theta in (0.0, math.pi / 2):
            out.append(dict(cls=cls, x=16, y=16, size=14, theta=theta, rgb=[255, 255, 255]))
    # Random states with the dataset's ranges (colours as any RGB triple).
    for i in range(30):
        out.append(dict(cls=i % 3, x=int(rng.randint(7, 25)), y=int(rng.randint(7, 25)),
                        size=int(rng.randint(7, 15)), theta=float(rng.uniform(0, 2 * math.pi)),
                        rgb=[int(v) for v in rng.randint(0, 256, size=3)]))
    # Off-grid values, as a model's decoded attributes give.
    for cls in range(3):
        out.append(dict(cls=cls, x=float(rng.uniform(7, 25)), y=float(rng.uniform(7, 25)),
                        size=float(rng.uniform(7, 14)), theta=float(rng.uniform(0, 2 * math.pi)),
                        rgb=[int(v) for v in rng.randint(0, 256, size=3)]))
    return [dict({"class": s.pop("cls")}, **s) for s in out]


def main():
    listing = []
    for i, state in enumerate(states()):
        name = f"{i:03d}.png"
        Image.fromarray(draw(state)).save(os.path.join(HERE, name))
        listing.append(dict(file=name, **state))
    with open(os.path.join(HERE, "states.json"), "w") as f:
        json.dump({"matplotlib": matplotlib.__version__, "image_size": SIZE, "states": listing},
                  f, indent=1)
        f.write("\n")
    print(f"wrote {len(listing)} images with matplotlib {matplotlib.__version__}")


if __name__ == "__main__":
    main()
