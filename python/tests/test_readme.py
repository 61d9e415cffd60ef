"""The Python examples of README.md and python/README.md run as written
(from the repository root, as they say)."""

import os
import re

import pytest

from conftest import REPO


def python_blocks(path):
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("readme", ["README.md", "python/README.md"])
def test_the_readmes_python_runs(readme, monkeypatch):
    blocks = python_blocks(REPO / readme)
    assert blocks, f"{readme} has no python block"
    monkeypatch.chdir(REPO)
    for block in blocks:
        exec(compile(block, readme, "exec"), {})
