"""The README's examples run as written (the TorchRL, RLlib and SuperSuit
ones need those frameworks and are left out)."""

import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = [b for b in re.findall(r"```python\n(.*?)```", README.read_text(), re.S) if not any(f in b for f in ("torchrl", "rllib", "supersuit"))]


def test_there_are_examples():
    assert len(BLOCKS) == 4


@pytest.mark.parametrize("code", BLOCKS, ids=["rollout", "vec_env", "policy", "snapshot"])
def test_example_runs(code, monkeypatch):
    monkeypatch.chdir(pathlib.Path(__file__).resolve().parents[2])
    exec(compile(code, str(README), "exec"), {})
