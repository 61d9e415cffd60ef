"""covertour.solve against `covertour solve --json` on shipped instances,
instances built from lists and numpy arrays, settings and the callback."""

import json

import numpy as np
import pytest

import covertour
from conftest import INSTANCES, cli

SHIPPED = [
    "tiny-path.json",
    "partition-levels-scene-4.json",
    "reference/tsplib/burma14.tsp",
    "reference/tsplib/gr17.tsp",
    "reference/tsplib/bayg29.tsp",
    "reference/gtsplib/11eil51.gtsp",
    "reference/rhtp/rhtp-like-30-300.json",
    "reference/rhtp/partition-paper-scene-6.json",
    "rhtp-exports/row-7.json",
]


@pytest.mark.parametrize("name", SHIPPED)
def test_solve_file_matches_the_command_line(name):
    path = INSTANCES / name
    expected = json.loads(cli("covertour", "solve", path, "--json").stdout)
    solution = covertour.solve_file(path)
    assert solution.status == "optimal"
    assert expected["status"] == "Optimal"
    assert solution.objective == pytest.approx(expected["objective"], rel=1e-12)
    assert solution.route == expected["route"]
    assert solution.selected == expected["selected"]
    assert solution.bound == pytest.approx(expected["bound"], rel=1e-12)
    assert solution.stats["nodes"] == expected["stats"]["nodes"]
    # the same object as the command line's, but for timing
    mine = json.loads(solution.to_json())
    assert mine.keys() == expected.keys()


def test_settings_reach_the_solver_as_the_flags_do():
    path = INSTANCES / "reference/tsplib/bayg29.tsp"
    flags = ["--node-selection", "depth-first", "--branching", "most-fractional", "--no-enumeration", "--node-limit", "3"]
    expected = json.loads(cli("covertour", "solve", path, "--json", *flags).stdout)
    solution = covertour.solve_file(
        path, node_selection="depth-first", branching="most-fractional", enumeration=False, node_limit=3
    )
    assert solution.stats["nodes"] == expected["stats"]["nodes"]
    assert solution.objective == pytest.approx(expected["objective"], rel=1e-12)
    assert solution.status == {"Optimal": "optimal", "NodeLimit": "node limit"}[expected["status"]]


TINY = dict(
    costs=[0.0, 1.0, 1.0, 0.0],
    coordinates=[(0.0, 0.0), (1.0, 0.5), (1.0, -0.5), (2.0, 0.0)],
    targets=[
        {"delta": 0.7, "cover": [(1, 0.8), (2, 0.5)]},
        {"delta": 0.7, "cover": [(1, 0.4), (2, 0.6)]},
    ],
    route="path",
    start=0,
    end=3,
    travel_weight=1.12,
    labels=["start", "stop A", "stop B", "goal"],
    name="tiny-path",
)


def test_an_instance_from_lists_is_the_shipped_file():
    from_lists = covertour.Instance(**TINY)
    from_file = covertour.Instance.from_file(INSTANCES / "tiny-path.json")
    assert json.loads(from_lists.to_json()) == json.loads(from_file.to_json())
    assert covertour.solve(from_lists).objective == covertour.solve(from_file).objective


def test_numpy_arrays_and_a_probability_matrix():
    coordinates = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [1.0, -1.0]])
    matrix = np.sqrt(((coordinates[:, None, :] - coordinates[None, :, :]) ** 2).sum(axis=2))
    probabilities = np.array([[0.0, 0.8, 0.0, 0.1], [0.0, 0.0, 0.0, 0.9]])
    by_matrix = covertour.Instance(
        np.array([0.0, 1.0, 0.0, 1.0]), distances=matrix, probabilities=probabilities,
        delta=np.array([0.7, 0.7]), start=0, end=2,
    )
    by_points = covertour.Instance(
        [0, 1, 0, 1], coordinates=coordinates, probabilities=probabilities.tolist(), delta=0.7, start=0, end=2
    )
    first, second = covertour.solve(by_matrix), covertour.solve(by_points)
    assert first.status == second.status == "optimal"
    assert first.route == second.route == [0, 1, 3, 2]
    assert first.objective == pytest.approx(2 + 2 + 2 * np.sqrt(2), rel=1e-12)
    assert by_matrix.objective_of(first.route) == pytest.approx(first.objective, rel=1e-12)


def test_the_callback_sees_incumbents_and_can_stop_the_solve():
    events = []
    solution = covertour.solve_file(INSTANCES / "reference/tsplib/bayg29.tsp", callback=events.append)
    kinds = {event["kind"] for event in events}
    assert "incumbent" in kinds and "progress" in kinds
    incumbents = [event["objective"] for event in events if event["kind"] == "incumbent"]
    assert incumbents == sorted(incumbents, reverse=True)
    assert incumbents[-1] == pytest.approx(solution.objective, rel=1e-12)

    class Stop(Exception):
        pass

    def stop(event):
        raise Stop(event["kind"])

    with pytest.raises(Stop):
        covertour.solve_file(INSTANCES / "reference/tsplib/bayg29.tsp", callback=stop)


def test_an_infeasible_instance_is_a_status_not_an_error():
    # the path 0 -> 1 cannot carry both mandatory extra nodes of an
    # exactly-one cluster
    instance = covertour.Instance(
        [0, 0, 0, 0], coordinates=[(0, 0), (1, 0), (0, 1), (1, 1)], start=0, end=1,
        mandatory=[True, True, True, True],
        targets=[{"exactly_one": True, "cover": [(2, 1.0), (3, 1.0)]}],
    )
    solution = covertour.solve(instance)
    assert solution.status == "infeasible"
    assert solution.objective is None and solution.route == []
