"""The examples run: the matplotlib figure of a plan, and a field study as
Dask tasks on a LocalCluster whose merged table is the single-machine CLI
run's (but for timing)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

from conftest import REPO, cli, without_columns, without_rows

EXAMPLES = REPO / "python" / "examples"


def test_plot_plan_writes_the_figure(tmp_path):
    out = tmp_path / "plan.png"
    completed = subprocess.run(
        [sys.executable, EXAMPLES / "plot_plan.py", REPO / "instances" / "scene-4.rhtp", out],
        capture_output=True, text=True, timeout=300,
    )
    assert completed.returncode == 0, completed.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    assert "energy" in completed.stdout


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_field_on_a_dask_local_cluster_is_the_single_machine_run(tmp_path):
    example = load_example("dask_field")
    out = tmp_path / "dask"
    example.main(["--length", "4", "--density", "3", "--seed", "2", "--samples", "3", "--shards", "5",
                  "--workers", "2", "--out", str(out)])
    field = tmp_path / "field.rhtp"
    cli("rhtp", "generate-field", "--length", 4, "--density", 3, "--seed", 2, "-o", field)
    single = tmp_path / "cli"
    cli("rhtp", "field", field, "--samples", 3, "--seed", 2, "--out", single)
    timing = {"plan_seconds"}
    mine, theirs = (out / "runs.csv").read_text(), (single / "runs.csv").read_text()
    assert len(mine.splitlines()) == len(theirs.splitlines()) > 10
    assert without_columns(mine, timing) == without_columns(theirs, timing)
    assert without_rows((out / "summary.csv").read_text(), "metric", timing) == without_rows(
        (single / "summary.csv").read_text(), "metric", timing
    )
