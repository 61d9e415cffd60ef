"""Run a field study on a Dask cluster: one Dask task per shard.

A field run (`rhtp field`) is a list of (cycle, sample) pairs; shard K of N
is a contiguous chunk of them, and `covertour.rhtp.merge` puts the shards'
results together into exactly the table of the unsharded run (everything
but timing). This script submits the N shards as Dask tasks, gathers their
shard texts and merges them:

    # one machine: a LocalCluster of --workers processes
    python python/examples/dask_field.py --length 20 --density 3 --samples 8 --shards 16 --out field-out

    # many machines: start a scheduler and workers (each with covertour
    # installed, `pip install ./python`), then point the script at it
    dask scheduler                      # on one machine, listens on :8786
    dask worker tcp://SCHEDULER:8786    # on every machine
    python python/examples/dask_field.py --scheduler tcp://SCHEDULER:8786 --length 1000 --density 5 --samples 32 --shards 256 --out field-out

The field scene travels to the workers as `.rhtp` text, so the workers need
no shared file system. `--out` gets runs.csv and summary.csv, as `rhtp field
--out` writes them. Dask is a dependency of this example only, not of the
package.
"""

import argparse
from pathlib import Path

from covertour import rhtp


def run_shard(scene_text: str, shard: tuple[int, int], options: dict) -> str:
    """One shard on a worker: the text of its shard file."""
    from covertour import rhtp as worker_rhtp

    scene = worker_rhtp.Scene.from_toml(scene_text)
    return worker_rhtp.field(scene, shard=shard, **options)


def run_on_dask(client, scene: "rhtp.Scene", shards: int, **options) -> "rhtp.FieldResult":
    """Runs `rhtp.field(scene, **options)` as `shards` Dask tasks on
    `client`'s cluster and merges them (the same table as one run)."""
    text = scene.to_toml()
    futures = [
        client.submit(run_shard, text, (index, shards), options, pure=False, key=f"field-shard-{index}-of-{shards}")
        for index in range(1, shards + 1)
    ]
    return rhtp.merge(client.gather(futures))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, help="a field scene (.rhtp); default: a generated one")
    parser.add_argument("--length", type=float, default=10.0, help="generated row length, m")
    parser.add_argument("--density", type=float, default=3.0, help="generated weeds per square metre")
    parser.add_argument("--seed", type=int, default=1, help="seed of the generated field and of the draws")
    parser.add_argument("--samples", type=int, default=4, help="MPOI draws of the whole field")
    parser.add_argument("--shards", type=int, default=8, help="Dask tasks")
    parser.add_argument("--time-limit", type=float, default=10.0, help="solver limit per plan, s")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    parser.add_argument("--out", type=Path, help="write runs.csv and summary.csv here")
    args = parser.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    if args.scene:
        scene = rhtp.Scene.from_file(args.scene)
    else:
        scene = rhtp.generate_field(args.length, args.density, seed=args.seed)
    options = dict(samples=args.samples, seed=args.seed, time_limit=args.time_limit, threads=1)
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    with client:
        result = run_on_dask(client, scene, args.shards, **options)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "runs.csv").write_text(result.runs_csv())
        (args.out / "summary.csv").write_text(result.summary_csv())
    summary = result.summary
    print(f"field {summary['scene']}: {summary['cycles']} cycles, {result.samples} samples, {args.shards} shards")
    print("| cycle | targets | RHTP energy | Naive energy |")
    print("|---:|---:|---:|---:|")
    for cycle in result.per_cycle:
        print(f"| {cycle['cycle']} | {cycle['targets']} | {cycle['rhtp']['energy']['mean']:.3f} "
              f"| {cycle['naive']['energy']['mean']:.3f} |")
    print(f"energy per metre: RHTP {summary['energy_per_metre']:.3f}, Naive-CAPM {summary['naive_energy_per_metre']:.3f}")
    return result


if __name__ == "__main__":
    main()
