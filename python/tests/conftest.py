"""Shared helpers for the fmaac package tests."""

import hashlib
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
FINGERPRINT = json.loads((pathlib.Path(__file__).parent / "fingerprint.json").read_text())
BUNDLED = REPO / "www" / "policies"


def scenario_action(t: int, u: int) -> int:
    """UAV u's action at step t in the fingerprint scenario (see
    core/tests/python_fingerprint.rs, which pins the same episode)."""
    return (t // 10 + 3 * u + (t * u) % 5) % 7


class Hasher:
    """SHA-256 over float32 arrays, little-endian, in call order."""

    def __init__(self):
        self._h = hashlib.sha256()

    def put(self, *arrays):
        for a in arrays:
            self._h.update(np.ascontiguousarray(a, dtype="<f4").tobytes())

    def hexdigest(self):
        return self._h.hexdigest()


@pytest.fixture(scope="session")
def trainer():
    """The native `trainer` binary (scripts/test sets FMAAC_TRAINER)."""
    path = os.environ.get("FMAAC_TRAINER")
    if not path:
        pytest.skip("FMAAC_TRAINER is not set: the path of a built `trainer` binary (scripts/test sets it)")
    if not os.access(path, os.X_OK):
        pytest.fail(f"FMAAC_TRAINER={path} is not an executable")

    def run(*args):
        out = subprocess.run([path, *args], check=True, capture_output=True, text=True)
        return out.stdout

    return run
