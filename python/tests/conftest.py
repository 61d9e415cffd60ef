"""Shared helpers: the repository's paths and the command-line tools the
bindings are checked against (built by `cargo build --release`, which the
README's test command runs first; `COVERTOUR_BIN_DIR` points elsewhere)."""

import csv
import io
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
INSTANCES = REPO / "instances"
BIN_DIR = Path(os.environ.get("COVERTOUR_BIN_DIR", REPO / "target" / "release"))


def binary(name: str) -> Path:
    path = BIN_DIR / name
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo build --release` first (or set COVERTOUR_BIN_DIR)")
    return path


def cli(name: str, *args, check: bool = True) -> subprocess.CompletedProcess:
    """Runs `covertour` or `rhtp` with `args` from the repository root."""
    completed = subprocess.run(
        [binary(name), *map(str, args)], cwd=REPO, capture_output=True, text=True, timeout=600
    )
    if check and completed.returncode != 0:
        raise AssertionError(f"{name} {' '.join(map(str, args))} failed: {completed.stderr}")
    return completed


def cli_error(name: str, *args) -> str:
    """The one-line message a failing command prints after `error: `."""
    completed = cli(name, *args, check=False)
    assert completed.returncode == 1, completed
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), completed.stderr
    return lines[0][len("error: ") :]


def without_columns(text: str, dropped: set[str]) -> list[list[str]]:
    """CSV rows without the named (timing) columns, header included."""
    rows = list(csv.reader(io.StringIO(text)))
    keep = [index for index, name in enumerate(rows[0]) if name not in dropped]
    return [[row[index] for index in keep] for row in rows]


def without_rows(text: str, column: str, dropped: set[str]) -> list[list[str]]:
    """CSV rows whose `column` holds none of `dropped`, header included."""
    rows = list(csv.reader(io.StringIO(text)))
    index = rows[0].index(column)
    return [rows[0]] + [row for row in rows[1:] if row[index] not in dropped]
