"""The README's examples run as written (the TorchRL, RLlib and SuperSuit
ones need those frameworks and are left out)."""

import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = [b for b in re.findall(r"```python\n(.*?)```", README.read_text(), re.S) if not any(f in b for f in ("torchrl", "rllib", "supersuit"))]


IDS = ["rollout", "vec_env", "policy", "snapshot", "train"]


def test_there_are_examples():
    assert len(BLOCKS) == len(IDS)


@pytest.mark.parametrize("code", BLOCKS, ids=IDS)
def test_example_runs(code, monkeypatch, tmp_path):
    # The training example writes its run folder where it runs; the others
    # read the repository's files.
    monkeypatch.chdir(tmp_path if "fmaac.train(" in code else pathlib.Path(__file__).resolve().parents[2])
    exec(compile(code, str(README), "exec"), {})
