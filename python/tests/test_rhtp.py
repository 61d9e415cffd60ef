"""covertour.rhtp against the `rhtp` command: the same plans on the shipped
scenes, the rasters the plans are made on, scenes from dicts, and field
runs and experiments (sharded and merged, too) with the same tables."""

import json
import tomllib

import numpy as np
import pytest

from covertour import rhtp
from conftest import INSTANCES, cli, without_columns, without_rows

SCENES = ["paper-example-4.rhtp", "scene-4.rhtp", "scene-6.rhtp", "row-7.rhtp"]


def assert_same_plan(plan, expected):
    assert plan.status == "optimal"
    assert expected["status"] == "Optimal"
    assert plan.objective == pytest.approx(expected["objective"], rel=1e-12)
    assert plan.energy == pytest.approx(expected["energy"], rel=1e-12)
    assert plan.path_length == pytest.approx(expected["path_length"], rel=1e-12)
    assert plan.regions == expected["regions"]
    assert [stop["region"] for stop in plan.stops] == [stop["region"] for stop in expected["stops"]]
    expected_poses = [[stop["pose"]["x"], stop["pose"]["y"]] for stop in expected["stops"]]
    np.testing.assert_array_equal(plan.poses, np.array(expected_poses).reshape(-1, 2))
    mine = json.loads(plan.to_json())
    mine.pop("times"), expected.pop("times")
    assert mine == expected


@pytest.mark.parametrize("name", SCENES)
def test_plan_file_matches_the_command_line(name):
    expected = json.loads(cli("rhtp", "plan", INSTANCES / name, "--json").stdout)
    assert_same_plan(rhtp.plan_file(INSTANCES / name), expected)


def test_the_path_goes_round_the_obstacles_as_the_command_line_says():
    path = INSTANCES / "obstacles-3.rhtp"
    expected = json.loads(cli("rhtp", "plan", path, "--json").stdout)
    plan = rhtp.plan_file(path)
    assert_same_plan(plan, expected)
    travelled = np.array([[point["x"], point["y"]] for point in expected["path"]])
    np.testing.assert_array_equal(plan.path, travelled)
    # the polyline starts and ends at the start and the goal, passes every
    # pose, and its length is the plan's
    assert len(plan.path) > len(plan.stops) + 2
    legs = np.diff(plan.path, axis=0)
    assert np.sqrt((legs**2).sum(axis=1)).sum() == pytest.approx(plan.path_length, rel=1e-12)
    for pose in plan.poses:
        assert any(np.array_equal(pose, point) for point in plan.path)


def test_without_obstacles_the_path_is_the_start_the_poses_and_the_goal():
    plan = rhtp.plan_file(INSTANCES / "scene-4.rhtp")
    assert len(plan.path) == len(plan.stops) + 2
    np.testing.assert_array_equal(plan.path[1:-1], plan.poses)


def test_the_options_reach_the_planner_as_the_flags_do():
    path = INSTANCES / "scene-4.rhtp"
    flags = ["--partition", "paper", "--coverage-model", "region-average"]
    expected = json.loads(cli("rhtp", "plan", path, "--json", *flags).stdout)
    scene = rhtp.Scene.from_file(path)
    assert_same_plan(rhtp.plan(scene, partition="paper", coverage_model="region-average"), expected)


def test_the_rasters_are_the_plans_own():
    plan = rhtp.plan_file(INSTANCES / "paper-example-4.rhtp")
    ptrm, partition = plan.ptrm, plan.partition
    assert ptrm.shape == partition.shape and ptrm.dtype == np.float64 and partition.dtype == np.int64
    x_min, x_max, y_min, y_max = plan.extent
    rows, columns = partition.shape
    assert (x_max - x_min) == pytest.approx(columns * plan.resolution)
    assert (y_max - y_min) == pytest.approx(rows * plan.resolution)
    assert ptrm.min() >= 0.0 and ptrm.max() <= 1.0 and ptrm.max() > 0.7
    assert partition.max() == plan.regions - 1 and partition.min() == -1
    # every region of the partition has cells, and each stop's pose lies in
    # a cell of its region where the PTRM is positive
    assert len(np.unique(partition[partition >= 0])) == plan.regions
    for stop, (x, y) in zip(plan.stops, plan.poses):
        row = int(np.floor((y - y_min) / plan.resolution))
        column = int(np.floor((x - x_min) / plan.resolution))
        assert partition[row, column] == stop["region"]
        assert ptrm[row, column] > 0.0


def test_a_scene_from_a_dict_plans_as_its_file():
    path = INSTANCES / "paper-example-4.rhtp"
    document = tomllib.loads(path.read_text())
    from_dict = rhtp.Scene(document)
    from_file = rhtp.Scene.from_file(path)
    assert from_dict.to_toml() == from_file.to_toml()
    assert from_dict.source == "<memory>" and from_file.source == str(path)
    first, second = rhtp.plan(from_dict), rhtp.plan(from_file)
    assert first.energy == second.energy and first.stops == second.stops
    assert [target["center"] for target in from_dict.targets] == [
        tuple(target["center"]) for target in document["targets"]
    ]


FIELD_TIMING = {"plan_seconds"}


@pytest.fixture(scope="module")
def field_file(tmp_path_factory):
    """A 3 m generated row, written by the command line."""
    path = tmp_path_factory.mktemp("field") / "row.rhtp"
    cli("rhtp", "generate-field", "--length", 3, "--density", 3, "--seed", 4, "-o", path)
    return path


def test_generate_field_is_the_command_lines(field_file):
    scene = rhtp.generate_field(3, 3, seed=4)
    assert scene.to_toml() == rhtp.Scene.from_file(field_file).to_toml()


def test_field_matches_the_command_line(field_file, tmp_path):
    out = tmp_path / "cli"
    cli("rhtp", "field", field_file, "--samples", 3, "--out", out)
    summary = json.loads(cli("rhtp", "field", field_file, "--samples", 3, "--json").stdout)
    result = rhtp.field(field_file, samples=3)
    assert without_columns(result.runs_csv(), FIELD_TIMING) == without_columns(
        (out / "runs.csv").read_text(), FIELD_TIMING
    )
    assert without_rows(result.summary_csv(), "metric", FIELD_TIMING) == without_rows(
        (out / "summary.csv").read_text(), "metric", FIELD_TIMING
    )
    table = result.per_cycle
    assert len(table) == summary["cycles"] == result.summary["cycles"] > 1
    for mine, theirs in zip(table, summary["per_cycle"]):
        assert mine["targets"] == theirs["targets"]
        assert mine["rhtp"]["energy"] == theirs["rhtp"]["energy"]
        assert mine["naive"]["stops"] == theirs["naive"]["stops"]


def test_field_shards_merge_into_the_unsharded_run(field_file, tmp_path):
    whole = rhtp.field(field_file, samples=3)
    texts = [rhtp.field(field_file, samples=3, shard=(index, 4)) for index in (1, 2, 3, 4)]
    merged = rhtp.merge(list(reversed(texts)))
    assert without_columns(merged.runs_csv(), FIELD_TIMING) == without_columns(whole.runs_csv(), FIELD_TIMING)
    # a shard text is the file the command line writes, and merges with it
    cli("rhtp", "field", field_file, "--samples", 3, "--shard", "2/4", "--out", tmp_path)
    files = [tmp_path / "shard-2-of-4.json"]
    mixed = rhtp.merge([texts[0], *files, texts[2], texts[3]])
    assert without_columns(mixed.runs_csv(), FIELD_TIMING) == without_columns(whole.runs_csv(), FIELD_TIMING)


EXPERIMENT_TIMING = {"planning_seconds"}


@pytest.fixture(scope="module")
def experiment_scenes(tmp_path_factory):
    """Four of the shipped experiment scenes (densities 1 and 5)."""
    folder = tmp_path_factory.mktemp("scenes")
    for name in ["density-1-01", "density-1-02", "density-5-01", "density-5-02"]:
        (folder / f"{name}.rhtp").write_text((INSTANCES / "experiments" / f"{name}.rhtp").read_text())
    return folder


@pytest.mark.parametrize("sweep", ["density", "radius"])
def test_experiment_matches_the_command_line(sweep, experiment_scenes, tmp_path):
    out = tmp_path / "cli"
    cli("rhtp", "experiment", sweep, "--samples", 3, "--scenes", experiment_scenes, "--out", out)
    result = rhtp.experiment(sweep, samples=3, scenes=experiment_scenes)
    assert without_columns(result.runs_csv(), EXPERIMENT_TIMING) == without_columns(
        (out / "runs.csv").read_text(), EXPERIMENT_TIMING
    )
    assert result.summary_markdown() == (out / "summary.md").read_text()
    written = tmp_path / "python"
    result.write(written)
    assert sorted(path.name for path in written.iterdir()) == sorted(path.name for path in out.iterdir())


def test_experiment_shards_merge_into_the_unsharded_run(experiment_scenes):
    whole = rhtp.experiment("density", samples=3, scenes=experiment_scenes)
    texts = [rhtp.experiment("density", samples=3, scenes=experiment_scenes, shard=f"{k}/3") for k in (1, 2, 3)]
    merged = rhtp.merge(texts)
    assert merged.runs == whole.runs
    assert without_columns(merged.runs_csv(), EXPERIMENT_TIMING) == without_columns(
        whole.runs_csv(), EXPERIMENT_TIMING
    )
    assert merged.summary_markdown() == whole.summary_markdown()
