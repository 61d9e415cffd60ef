# %% [markdown]
# # Plan a scene and plot the PTRM, the partition and the plan
#
# A notebook-style script (cells marked `# %%`, as Jupyter, VS Code and
# jupytext read them): plan a shipped scene with `covertour.rhtp`, then draw
# the probabilistic target reachability map, the task space partition and
# the plan's poses with matplotlib. Run it as a script:
#
#     python python/examples/plot_plan.py [SCENE.rhtp] [OUT.png]
#
# It writes the figure (default `plan.png`) and prints the plan.

# %%
import sys
from pathlib import Path

import matplotlib

if __name__ == "__main__" and "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # a file, no window
import matplotlib.pyplot as plt
import numpy as np

from covertour import rhtp

REPO = Path(__file__).resolve().parents[2]
scene_path = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "instances" / "paper-example-4.rhtp"
out_path = Path(sys.argv[2]) if len(sys.argv) > 2 else Path("plan.png")

# %% Plan the scene: the same pipeline and answer as `rhtp plan SCENE`.
scene = rhtp.Scene.from_file(scene_path)
plan = rhtp.plan(scene)
print(plan)
for number, stop in enumerate(plan.stops, start=1):
    pose = stop["pose"]
    served = ", ".join(f"T{target} ({probability:.3f})" for target, probability in stop["pose_probabilities"])
    print(f"stop {number}: pose ({pose['x']:.3f}, {pose['y']:.3f}) in region Q{stop['region']}: {served}")
print(f"energy {plan.energy:.4f}, path length {plan.path_length:.4f} m, solver {plan.status}")

# %% The rasters are numpy arrays over the partition's raster, row 0 at the
# lowest y: `origin="lower"` with the plan's extent puts them in metres.
ptrm, partition = plan.ptrm, plan.partition
start, goal = scene.start_goal
path = np.vstack([start, plan.poses, goal])
centres = np.array([target["center"] for target in scene.targets])


def draw_scene(axes, title):
    """Targets (TROI discs), the path and the poses over a raster."""
    for centre, target in zip(centres, scene.targets):
        axes.add_patch(plt.Circle(centre, target["radius"], fill=False, color="black", linestyle="--"))
    axes.plot(path[:, 0], path[:, 1], "-", color="tab:blue", linewidth=1.5, label="path")
    axes.plot(plan.poses[:, 0], plan.poses[:, 1], "o", color="tab:blue", label="poses")
    axes.plot(*start, "s", color="tab:green", label="start")
    axes.plot(*goal, "s", color="tab:red", label="goal")
    axes.plot(centres[:, 0], centres[:, 1], "x", color="black", label="TROI centres")
    axes.set_title(title)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")


figure, (left, middle, right) = plt.subplots(1, 3, figsize=(16, 5), constrained_layout=True)
image = left.imshow(ptrm, origin="lower", extent=plan.extent, cmap="Reds", vmin=0, vmax=1)
figure.colorbar(image, ax=left, label="highest p_i")
draw_scene(left, "PTRM")

# Regions in a repeating palette, cells outside every region white.
labels = np.ma.masked_less(partition, 0)
middle.imshow(labels % 20, origin="lower", extent=plan.extent, cmap="tab20", interpolation="nearest")
draw_scene(middle, f"partition ({plan.regions} regions)")

chosen = np.isin(partition, [stop["region"] for stop in plan.stops])
right.imshow(np.where(chosen, 1.0, np.where(partition >= 0, 0.15, 0.0)), origin="lower",
             extent=plan.extent, cmap="Blues", vmin=0, vmax=1)
draw_scene(right, f"plan: {len(plan.stops)} stops, energy {plan.energy:.3f}")
right.legend(loc="upper right", fontsize="small")

figure.suptitle(f"{scene.name}: {len(scene.targets)} targets")
figure.savefig(out_path, dpi=110)
print(f"wrote {out_path}")
