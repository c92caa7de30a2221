# Readers of the files gwrl writes, for the bench/ scripts (numpy only): a dataset's
# attributes and raw states (src/envs/dataset.cpp, docs/datasets.md: a 256-byte
# little-endian header, then aligned sections) and a VAE stage's latents
# (src/models/latents.cpp: "GWLATENT", version, reserved, rows, cols, key, then float32s).
import struct

import numpy as np


def _dataset_bytes(path):
    raw = open(path, "rb").read()
    if raw[:8] != b"GWRLDATA":
        raise SystemExit(f"{path}: not a gwrl dataset")
    return raw


def read_dataset_attrs(path):
    """Attributes [count, attr_dim] (float32) and the training-set size."""
    raw = _dataset_bytes(path)
    count, train = struct.unpack_from("<qq", raw, 48)
    _, attr_dim = struct.unpack_from("<ii", raw, 64)
    off_attrs = struct.unpack_from("<Q", raw, 136)[0]
    return np.frombuffer(raw, np.float32, count * attr_dim, off_attrs).reshape(count, attr_dim), train


def read_dataset_states(path):
    """Raw states [count, state_dim] (float64) and the training-set size."""
    raw = _dataset_bytes(path)
    count, train = struct.unpack_from("<qq", raw, 48)
    _, _, state_dim, _ = struct.unpack_from("<4i", raw, 64)
    off_states = struct.unpack_from("<Q", raw, 144)[0]
    s = np.frombuffer(raw, np.float32, count * state_dim, off_states).reshape(count, state_dim)
    return s.astype(np.float64), train


def read_latents(path):
    """Posterior means [rows, cols] (float32) written by the VAE stage."""
    raw = open(path, "rb").read()
    if raw[:8] != b"GWLATENT":
        raise SystemExit(f"{path}: not a gwrl latents file")
    rows, cols = struct.unpack_from("<qq", raw, 16)
    return np.frombuffer(raw, np.float32, rows * cols, 40).reshape(rows, cols)
