#!/usr/bin/python3
# Writes the seed corpora of tests/fuzz/corpus/ that are not plain text: a checkpoint, a
# dataset file and the router's structured inputs, each small and valid, in the formats
# of src/nn/checkpoint.h and src/envs/dataset.cpp. The run store seed comes from a real
# `gwrl` run (docs/security.md). Run from the repository root.
import json, struct, pathlib

root = pathlib.Path("tests/fuzz/corpus")

def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h

def checkpoint(tensors, metadata=b'{"kind":"seed"}'):
    payload = struct.pack("<Q", len(metadata)) + metadata + struct.pack("<Q", len(tensors))
    for name, dims in tensors:
        n = 1
        for d in dims:
            n *= d
        payload += struct.pack("<I", len(name)) + name + struct.pack("<I", len(dims))
        payload += b"".join(struct.pack("<q", d) for d in dims)
        payload += b"".join(struct.pack("<f", 0.25 * i) for i in range(n))
    return b"GWRLCKPT" + struct.pack("<IQ", 1, len(payload)) + payload + struct.pack("<Q", fnv1a64(payload))

# Byte 0 is the harness's mode: odd patches length and checksum, even leaves them.
for i, t in enumerate([[(b"w", [2, 3]), (b"b", [3])], [(b"enc.0.weight", [1, 1, 2, 2])], []]):
    (root / "checkpoint" / f"seed{i}").write_bytes(bytes([i % 2]) + checkpoint(t))

def dataset(count=3, image=4, attr=2, state=2, names=b"x\0y\0"):
    def align(v):
        return (v + 63) // 64 * 64
    at = align(256)
    offs = []
    sizes = [count * image * image * 3, count * attr * 4, count * state * 4, 8, 8, 8, 8, len(names)]
    for s in sizes:
        offs.append(at)
        at = align(at + s)
    head = b"GWRLDATA" + struct.pack("<II", 1, 256) + b"simple-shapes".ljust(32, b"\0")
    head += struct.pack("<qqiiiiQd", count, 2, image, attr, state, 0, 7, 0.5)
    head += struct.pack("<qqqq", 1, 1, 1, 1)
    head += struct.pack("<" + "Q" * 8, *offs[:7], offs[7]) + struct.pack("<QQ", len(names), at)
    head = head.ljust(256, b"\0")
    body = bytearray(at - 256)
    def put(off, data):
        body[off - 256:off - 256 + len(data)] = data
    put(offs[3], struct.pack("<q", 0)); put(offs[4], struct.pack("<q", 1))
    put(offs[5], struct.pack("<q", 1)); put(offs[6], struct.pack("<q", 2))
    put(offs[7], names)
    return head + bytes(body)

(root / "dataset" / "seed_raw").write_bytes(b"\0" + dataset())
(root / "dataset" / "seed_fixed").write_bytes(b"\1" + dataset()[:256])

routes = ["GET /api/health", "GET /api/options", "GET /api/experiments", "POST /api/experiments",
          "GET /api/experiments/{}", "POST /api/experiments/{}/cancel", "DELETE /api/experiments/{}",
          "GET /api/experiments/{}/stages", "GET metrics?stage={}", "GET /api/experiments/{}/metrics",
          "GET /api/experiments/{}/artifacts", "GET artifacts/{}", "GET results", "GET results.csv",
          "GET /api/policies?experiment={}", "POST /api/episodes", "GET /api/episodes/{}",
          "POST /api/episodes/{}/step", "DELETE /api/episodes/{}", "GET stream", "GET /{}"]
tiny = {"name": "seed", "preset": "smoke", "config": {"environments": ["simple-shapes"], "regimes": ["full"],
        "representations": ["attr", "v", "gw"], "train_modalities": ["attr", "v"], "algorithms": ["ppo"],
        "seeds": 2, "eval_episodes": 3}}
structured = {3: ("", json.dumps(tiny)), 4: ("1", ""), 5: ("1", ""), 6: ("2", ""), 7: ("1", ""),
              8: ("vae-full", ""), 11: ("figures/figure3.svg", ""), 14: ("1", ""),
              15: ("", json.dumps({"policy": "p1", "modality": "v", "seed": 3})), 16: ("ep1", ""),
              17: ("ep1", "{}"), 20: ("js/app.js", "")}
for i in range(len(routes)):
    param, body = structured.get(i, ("1", ""))
    (root / "router" / f"route{i:02d}").write_bytes(bytes([1, i]) + (param + "\n" + body).encode())
raw = [b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n",
       b"POST /api/experiments HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n"
       b"Origin: http://localhost\r\nContent-Length: 17\r\n\r\n{\"preset\":\"quick\"}",
       b"GET /?token=abc HTTP/1.1\r\nHost: [::1]:8080\r\nCookie: gwrl_token_1=x\r\n\r\n",
       b"GET /api/experiments/1/artifacts/..%2f..%2fetc%2fpasswd HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"]
for i, r in enumerate(raw):
    (root / "router" / f"raw{i}").write_bytes(b"\0" + r)

