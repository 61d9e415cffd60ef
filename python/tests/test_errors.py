"""Bad input raises the typed exception with the message the command line
prints after `error: `, and never takes the interpreter down."""

import subprocess
import sys

import pytest

import covertour
from covertour import rhtp
from conftest import INSTANCES, REPO, cli_error

BAD_INSTANCES = {
    "missing.json": None,
    "syntax.json": '{"format": "covertour/1", "nodes": [',
    "unknown-key.json": '{"format": "covertour/1", "route": "path", "start": 0, "end": 1, "travel_weight": 1,'
    ' "nodes": [{"cost": 0, "x": 0, "y": 0}, {"cost": 0, "x": 1, "y": 0}], "distance": "euclidean",'
    ' "targets": [], "colour": "red"}',
    "negative-cost.json": '{"format": "covertour/1", "route": "path", "start": 0, "end": 1, "travel_weight": 1,'
    ' "nodes": [{"cost": -1, "x": 0, "y": 0}, {"cost": 0, "x": 1, "y": 0}], "distance": "euclidean",'
    ' "targets": []}',
    "bad.tsp": "NAME : bad\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 x 1\nEOF\n",
    "binary.tsp": "NAME : \udcff\udcfe\n",
    "empty.gtsp": "",
}


def write(folder, name, text):
    path = folder / name
    if text is not None:
        path.write_bytes(text.encode("utf-8", "surrogateescape"))
    return path


@pytest.mark.parametrize("name", sorted(BAD_INSTANCES))
def test_bad_instance_files_raise_read_error_with_the_cli_message(name, tmp_path):
    path = write(tmp_path, name, BAD_INSTANCES[name])
    expected = cli_error("covertour", "solve", path)
    with pytest.raises(covertour.ReadError) as raised:
        covertour.solve_file(path)
    assert str(raised.value) == expected
    with pytest.raises(covertour.CovertourError):
        covertour.Instance.from_file(path)


SCENE = (INSTANCES / "paper-example-4.rhtp").read_text()
BAD_SCENES = {
    "missing.rhtp": None,
    "syntax.rhtp": "name = [",
    "unknown-key.rhtp": SCENE + "\ncolour = 'red'\n",
    "delta.rhtp": SCENE.replace("delta = 0.7", "delta = 1.5", 1),
    "outside.rhtp": SCENE + "\n[[targets]]\ncenter = [5.0, 5.0]\nradius = 0.2\n",
}


@pytest.mark.parametrize("name", sorted(BAD_SCENES))
def test_bad_scene_files_raise_scene_error_with_the_cli_message(name, tmp_path):
    path = write(tmp_path, name, BAD_SCENES[name])
    expected = cli_error("rhtp", "plan", path)
    with pytest.raises(rhtp.SceneError) as raised:
        rhtp.plan_file(path)
    assert str(raised.value) == expected


def test_an_infeasible_scene_raises_plan_error_with_the_cli_message(tmp_path):
    # at delta 0.99 no stop of the pose model reaches the first weed
    text = SCENE.replace("delta = 0.7", "delta = 0.99", 1)
    assert text != SCENE
    path = write(tmp_path, "infeasible.rhtp", text)
    expected = cli_error("rhtp", "plan", path)
    with pytest.raises(rhtp.PlanError) as raised:
        rhtp.plan_file(path)
    assert str(raised.value) == expected
    assert str(raised.value).startswith(f"{path}: cannot plan: ")


def test_bad_settings_raise_settings_error():
    instance = covertour.Instance.from_file(INSTANCES / "tiny-path.json")
    expected = cli_error("covertour", "solve", INSTANCES / "tiny-path.json", "--gap=-1")
    with pytest.raises(covertour.SettingsError) as raised:
        covertour.solve(instance, gap=-1)
    assert str(raised.value) == expected
    for settings in [{"colour": "red"}, {"backend": "cplex"}, {"node_limit": -3}, {"heuristics": "yes"},
                     {"time_limit": float("nan")}, {"time_limit": "1"}]:
        with pytest.raises(covertour.SettingsError):
            covertour.solve(instance, **settings)
    with pytest.raises(covertour.SolveError):
        covertour.solve(instance, start=[0, 9, 3])
    with pytest.raises(covertour.SettingsError):
        rhtp.plan_file(INSTANCES / "scene-4.rhtp", time_limit=0)
    with pytest.raises(covertour.SettingsError):
        rhtp.plan_file(INSTANCES / "scene-4.rhtp", partition="voronoi")


def test_bad_lists_raise_read_error_or_type_error():
    points = [(0, 0), (1, 0)]
    with pytest.raises(covertour.ReadError, match=r"^<memory>: .*nodes\[1\]\.cost"):
        covertour.Instance([0, -1], coordinates=points, start=0, end=1)
    with pytest.raises(covertour.ReadError, match=r"^<memory>: .*delta"):
        covertour.Instance([0, 0], coordinates=points, start=0, end=1, targets=[{"delta": 2, "cover": [[0, 0.5]]}])
    with pytest.raises(covertour.ReadError):
        covertour.Instance([0, 0], distances=[[0, 1], [2, 0]], start=0, end=1)
    with pytest.raises(TypeError):
        covertour.Instance([0, 0], coordinates=[(0, 0)], start=0, end=1)
    with pytest.raises(TypeError):
        covertour.Instance([0, float("nan")], coordinates=points, start=0, end=1)
    with pytest.raises(TypeError):
        covertour.Instance([0, 0], start=0, end=1)


def test_bad_scene_dicts_raise_scene_error_or_type_error():
    with pytest.raises(rhtp.SceneError, match=r"^<memory>: "):
        rhtp.Scene({"name": "x", "field": {"min": [0.0, 0.0], "max": [1.0, 1.0]}, "targets": [], "colour": 1})
    with pytest.raises(rhtp.SceneError, match=r"^<memory>: "):
        rhtp.Scene({"field": "everywhere"})
    with pytest.raises(TypeError):
        rhtp.Scene({"name": None})
    with pytest.raises(TypeError):
        rhtp.Scene([1, 2, 3])


def test_bad_shards_raise_shard_error_with_the_cli_message(tmp_path):
    path = write(tmp_path, "shard-1-of-2.json", '{"format": "rhtp-shard/1"}')
    expected = cli_error("rhtp", "merge", path)
    with pytest.raises(rhtp.ShardError) as raised:
        rhtp.merge([path])
    assert str(raised.value) == expected
    field = str(INSTANCES / "row-7.rhtp")
    with pytest.raises(rhtp.ShardError) as raised:
        rhtp.field(field, shard="3/2")
    assert str(raised.value) == cli_error("rhtp", "field", field, "--shard", "3/2", "--out", tmp_path)
    lone = rhtp.field(field, shard=(1, 2))
    with pytest.raises(rhtp.ShardError):
        rhtp.merge([lone])
    with pytest.raises(rhtp.ShardError):
        rhtp.merge(["not json"])


def test_bad_field_parameters_raise_field_error_with_the_cli_message(tmp_path):
    expected = cli_error("rhtp", "generate-field", "--length=-1", "--density", "3", "-o", tmp_path / "x.rhtp")
    with pytest.raises(rhtp.FieldError) as raised:
        rhtp.generate_field(-1, 3)
    assert str(raised.value) == expected


def test_hostile_calls_in_a_child_interpreter_end_in_exceptions_not_crashes(tmp_path):
    # Everything above, and garbage, in a fresh interpreter: it must exit
    # normally having caught an exception for each call.
    script = f"""
import covertour, random
from covertour import rhtp
random.seed(7)
calls = 0
for size in range(60):
    data = bytes(random.randrange(256) for _ in range(size * 7))
    for name in ["g.json", "g.tsp", "g.gtsp", "g.rhtp"]:
        path = {str(tmp_path)!r} + "/" + name
        open(path, "wb").write(data)
        for call in (covertour.solve_file, rhtp.plan_file, lambda p: rhtp.merge([p])):
            try:
                call(path)
            except (covertour.CovertourError, TypeError, ValueError):
                calls += 1
for value in [None, 1, "x", [1], {{"a": object()}}, float("inf")]:
    for call in (lambda v: covertour.Instance(v), lambda v: rhtp.Scene(v), lambda v: covertour.solve(v)):
        try:
            call(value)
        except (covertour.CovertourError, TypeError, ValueError):
            calls += 1
print(calls)
"""
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert int(completed.stdout) >= 60 * 4 * 3


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    # The Fig. 5 experiment takes about 16 s; Ctrl-C one second in must
    # stop it at the next check and raise KeyboardInterrupt.
    script = """
import signal, sys, time
from covertour import rhtp
# as an interactive interpreter has it, even where the parent (a background
# job of a non-interactive shell) ignores SIGINT
signal.signal(signal.SIGINT, signal.default_int_handler)
print("started", flush=True)
clock = time.monotonic()
try:
    rhtp.experiment("density", samples=1000)
except KeyboardInterrupt:
    print(f"interrupted after {time.monotonic() - clock:.2f} s", flush=True)
    sys.exit(0)
sys.exit(3)
"""
    import signal
    import time

    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, cwd=REPO)
    assert child.stdout.readline().strip() == "started"
    time.sleep(1.0)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    seconds = float(out.split()[2])
    assert seconds < 10.0, out
