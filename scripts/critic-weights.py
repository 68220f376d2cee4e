#!/usr/bin/env python3
"""How large the attention critic's key, query and value weights are in a
checkpoint (root mean square), beside their size at initialisation.

Keys and queries meet only in their product (the attention scores), so
when both shrink toward zero the scores do too and the attention turns
uniform for good: the gradient of either is proportional to the other.
This shows whether that happened, where the logged attention entropy
only shows that the attention is uniform.

    scripts/critic-weights.py runs/five-uav/maac-pairs-pairdrive-15k-s1/checkpoints/*.safetensors

A checkpoint's critic tensors are stored as `critic/0`, `critic/1`, ...
in the order the critic's fields visit them (learn/src/nets/critic.rs:
SE weight and bias, SAE's observation weight and bias, SAE's action
weight, then K, Q and V), so K, Q and V are `critic/5`, `critic/6` and
`critic/7` for MAAC and F-MAAC alike. Needs only the standard library.
"""

import argparse
import json
import math
import struct
import sys
from array import array
from pathlib import Path

KEYS, QUERIES, VALUES = "critic/5", "critic/6", "critic/7"


def tensors(path: Path) -> tuple[dict, bytes, int]:
    """The SafeTensors header, the file's bytes and where the data starts."""
    raw = path.read_bytes()
    if len(raw) < 8:
        raise ValueError("too short to be a SafeTensors file")
    (n,) = struct.unpack("<Q", raw[:8])
    if 8 + n > len(raw):
        raise ValueError("its header runs past the end of the file")
    return json.loads(raw[8 : 8 + n]), raw, 8 + n


def rms(header: dict, raw: bytes, base: int, name: str) -> tuple[float, list[int]]:
    entry = header.get(name)
    if entry is None or entry.get("dtype") != "F32":
        raise ValueError(f"no float tensor {name}: not a MAAC / F-MAAC checkpoint?")
    start, end = entry["data_offsets"]
    values = array("f")
    values.frombytes(raw[base + start : base + end])
    if sys.byteorder != "little":
        values.byteswap()
    return math.sqrt(sum(v * v for v in values) / max(len(values), 1)), entry["shape"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints", nargs="+", type=Path, help="checkpoint .safetensors files")
    args = ap.parse_args()
    print("| checkpoint | K | Q | V | at initialisation |")
    print("|---|---:|---:|---:|---:|")
    failed = False
    for path in args.checkpoints:
        try:
            header, raw, base = tensors(path)
            (k, shape), (q, q_shape), (v, v_shape) = (rms(header, raw, base, n) for n in (KEYS, QUERIES, VALUES))
            # K, Q and V are each one square layer of the encoder width;
            # anything else means the critic's fields moved.
            if len(shape) != 2 or shape[0] != shape[1] or not shape == q_shape == v_shape:
                raise ValueError(f"{KEYS}, {QUERIES}, {VALUES} are not K, Q, V (shapes {shape}, {q_shape}, {v_shape})")
            # Uniform in +-1/sqrt(fan in), fan in = the encoder width.
            init = 1 / math.sqrt(3 * shape[0])
        except (OSError, ValueError) as e:
            print(f"{path}: {e}", file=sys.stderr)
            failed = True
            continue
        name = f"{path.parent.parent.name}/{path.name}" if path.parent.name == "checkpoints" else str(path)
        print(f"| {name} | {k:.2e} | {q:.2e} | {v:.2e} | {init:.2e} |")
    if failed:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
