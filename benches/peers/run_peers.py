#!/usr/bin/env python3
"""Solve instances with covertour and with general-purpose peers, side by side.

For every instance file (covertour/1 JSON, TSPLIB .tsp, GTSPLIB .gtsp) this
script, in one run and one after the other:

1. runs `covertour solve FILE --json --quiet --time-limit T` and takes the
   engine's own solve time (`stats.time_seconds`: after reading the file);
2. exports the compact MILP (`covertour export --format mps`) and solves it
   with HiGHS (highspy) and SCIP (pyscipopt), timing only the solve call;
3. exports the instance with explicit distances (`--format json`) and solves
   it with OR-Tools CP-SAT (AddCircuit with a self-loop literal for every
   skipped node), timing only the solve call;
4. optionally (`--peers ...,scip-lazy`) solves the edge formulation with SCIP
   and a constraint handler that adds subtour cuts for the connected
   components of integer points;

and prints a markdown table with each peer's time, status and the ratio
peer time / engine time (">=" when the peer hit the time limit), then a
summary table (the README's; also written by `--markdown FILE`): at the
limit, a peer's incumbent relative to the engine's objective, and no ratio
where the engine itself was stopped by the limit. `--json FILE` keeps every
measurement; `--from-json FILE` prints the summary of such a file again.

Every solver runs single-threaded by default (`--threads`), like the engine.

CP-SAT needs integer data. The objective is scaled by `--scale` (default
1e6) and rounded to the nearest integer: exact for integer data (TSPLIB,
GTSPLIB), otherwise each coefficient is off by at most 0.5 / scale, and the
objective reported is recomputed in floating point from the route found.
Coverage rows are those of the solver (`sum_j min(a_ij / b_i, 1) y_j >= 1`,
`a_ij = -ln(1 - P_ij)`, `b_i = -ln(1 - delta_i)`), scaled conservatively:
coefficients rounded down, the right-hand side 1 * scale kept, so every
selection CP-SAT accepts meets the real demand; a selection whose real
slack is below (number of cover nodes) / scale could be refused, which the
script detects by comparing the objective with the engine's.

Usage (from the repository root):

    python3 -m venv benches/peers/.venv
    benches/peers/.venv/bin/pip install -r benches/peers/requirements.txt
    cargo build --release --bin covertour
    benches/peers/.venv/bin/python benches/peers/run_peers.py \
        --time-limit 30 --markdown peers.md FILES...
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# Objectives that differ by more than this (relative) are flagged.
AGREEMENT_TOLERANCE = 1e-6


def default_binary() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "covertour"


def run_engine(binary: Path, instance: Path, time_limit: float) -> dict:
    started = time.perf_counter()
    output = subprocess.run(
        [str(binary), "solve", str(instance), "--json", "--quiet", "--time-limit", str(time_limit)],
        check=True,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - started
    solution = json.loads(output.stdout)
    return {
        "status": solution["status"],
        "objective": solution["objective"],
        "time": solution["stats"]["time_seconds"],
        "wall": wall,
        "nodes": solution["stats"]["nodes"],
    }


def export(binary: Path, instance: Path, fmt: str, out: Path) -> None:
    subprocess.run(
        [str(binary), "export", str(instance), "--format", fmt, "-o", str(out)],
        check=True,
        capture_output=True,
        text=True,
    )


def run_highs(mps: Path, time_limit: float, threads: int) -> dict:
    import highspy

    highs = highspy.Highs()
    highs.setOptionValue("output_flag", False)
    highs.setOptionValue("time_limit", float(time_limit))
    highs.setOptionValue("threads", threads)
    highs.readModel(str(mps))
    started = time.perf_counter()
    highs.run()
    elapsed = time.perf_counter() - started
    status = highs.modelStatusToString(highs.getModelStatus())
    info = highs.getInfo()
    objective = info.objective_function_value if info.primal_solution_status == 2 else None
    return {"status": status, "objective": objective, "time": elapsed,
            "optimal": status == "Optimal"}


def optimize_scip(model, time_limit: float, threads: int) -> dict:
    """Solves a built SCIP model under the limits, timing only the solve."""
    model.setParam("limits/time", float(time_limit))
    model.setParam("parallel/maxnthreads", threads)
    started = time.perf_counter()
    model.optimize()
    elapsed = time.perf_counter() - started
    status = model.getStatus()
    objective = model.getObjVal() if model.getNSols() > 0 else None
    return {"status": status, "objective": objective, "time": elapsed,
            "optimal": status == "optimal"}


def run_scip(mps: Path, time_limit: float, threads: int) -> dict:
    from pyscipopt import Model

    model = Model()
    model.hideOutput()
    model.readProblem(str(mps))
    return optimize_scip(model, time_limit, threads)


def instance_data(path: Path) -> dict:
    """Reads the explicit-matrix covertour/1 JSON that `export --format json` writes."""
    data = json.loads(path.read_text())
    count = len(data["nodes"])
    route = data["route"]
    start, end = data.get("start"), data.get("end")
    if route == "path":
        kind = "path"
    elif start is not None:
        kind, end = "depot", start
    else:
        kind = "free"
    required = [bool(node.get("mandatory", False)) for node in data["nodes"]]
    if kind == "path":
        required[start] = required[end] = True
    elif kind == "depot":
        required[start] = True
    return {
        "count": count,
        "kind": kind,
        "start": start,
        "end": end,
        "cost": [node["cost"] for node in data["nodes"]],
        "required": required,
        "matrix": data["distance"]["matrix"],
        "weight": data["travel_weight"],
        "targets": data["targets"],
    }


def coverage_row(target: dict) -> list[tuple[int, float]]:
    """The solver's capped, normalised coverage row (see model.rs coverage_rows)."""
    delta = target["delta"]
    if delta >= 1.0:
        return [(node, 1.0) for node, probability in target["cover"] if probability >= 1.0]
    requirement = -math.log1p(-delta)
    row = []
    for node, probability in target["cover"]:
        if probability <= 0.0:
            continue
        log = math.inf if probability >= 1.0 else -math.log1p(-probability)
        row.append((node, min(log / requirement, 1.0)))
    return row


def run_cpsat(json_path: Path, time_limit: float, threads: int, scale: float) -> dict:
    from ortools.sat.python import cp_model

    data = instance_data(json_path)
    count, kind = data["count"], data["kind"]
    model = cp_model.CpModel()
    visit = [model.NewBoolVar(f"y{j}") for j in range(count)]
    for j in range(count):
        if data["required"][j]:
            model.Add(visit[j] == 1)
    arcs = []
    arc_literals = {}
    objective = []
    for j in range(count):
        for k in range(count):
            if j == k:
                continue
            if kind == "path" and (j, k) == (data["end"], data["start"]):
                continue  # replaced by the fixed closing arc below
            literal = model.NewBoolVar(f"arc{j}_{k}")
            arc_literals[j, k] = literal
            arcs.append((j, k, literal))
            cost = round(scale * data["weight"] * data["matrix"][j][k])
            if cost:
                objective.append(cost * literal)
    if kind == "path":
        arcs.append((data["end"], data["start"], model.NewConstant(1)))
    # Self loops: a skipped node, or the one node of a one-node tour.
    alone = []
    for j in range(count):
        loop = model.NewBoolVar(f"skip{j}")
        may_be_alone = kind == "free" or (kind == "depot" and j == data["start"])
        if may_be_alone:
            single = model.NewBoolVar(f"alone{j}")
            model.AddImplication(single, visit[j])
            for k in range(count):
                if k != j:
                    model.AddImplication(single, visit[k].Not())
            alone.append(single)
            # loop == (not visit) or single
            model.AddBoolOr([visit[j].Not(), single]).OnlyEnforceIf(loop)
            model.AddImplication(visit[j].Not(), loop)
            model.AddImplication(single, loop)
        else:
            model.Add(loop + visit[j] == 1)
        arcs.append((j, j, loop))
    model.AddCircuit(arcs)
    if kind == "free":
        model.Add(sum(visit) >= 1)
    for j in range(count):
        cost = round(scale * data["cost"][j])
        if cost:
            objective.append(cost * visit[j])
    for target in data["targets"]:
        if target.get("exactly_one"):
            model.Add(sum(visit[node] for node, _ in target["cover"]) == 1)
            continue
        row = coverage_row(target)
        model.Add(sum(math.floor(scale * c) * visit[node] for node, c in row) >= round(scale))
    model.Minimize(sum(objective))
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = float(time_limit)
    solver.parameters.num_workers = threads
    started = time.perf_counter()
    status = solver.Solve(model)
    elapsed = time.perf_counter() - started
    name = solver.StatusName(status)
    objective_value = None
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        # Recompute in floating point from the chosen nodes and arcs.
        objective_value = sum(data["cost"][j] for j in range(count) if solver.Value(visit[j]))
        for (j, k), literal in arc_literals.items():
            if solver.Value(literal):
                objective_value += data["weight"] * data["matrix"][j][k]
    return {"status": name, "objective": objective_value, "time": elapsed,
            "optimal": status == cp_model.OPTIMAL}


def min_route_nodes(data: dict) -> int:
    """Required nodes plus greedily chosen disjoint exactly-one clusters (as
    `covertour::io::milp::min_route_nodes`)."""
    taken = list(data["required"])
    total = sum(taken)
    for target in data["targets"]:
        if target.get("exactly_one") and all(not taken[node] for node, _ in target["cover"]):
            total += 1
            for node, _ in target["cover"]:
                taken[node] = True
    return total


def run_scip_lazy(json_path: Path, time_limit: float, threads: int) -> dict:
    """SCIP on the edge formulation with subtour elimination constraints added
    lazily by a constraint handler (connected components of integer points)."""
    from pyscipopt import Conshdlr, Model, SCIP_RESULT, quicksum

    data = instance_data(json_path)
    count, kind = data["count"], data["kind"]
    model = Model()
    model.hideOutput()
    visit = [model.addVar(f"y{j}", vtype="B", lb=1 if data["required"][j] else 0,
                          obj=data["cost"][j]) for j in range(count)]
    at_least_three = min_route_nodes(data) >= 3
    edges = {}
    for j in range(count):
        for k in range(j + 1, count):
            double = kind != "path" and not at_least_three and (
                kind == "free" or data["start"] in (j, k))
            edges[j, k] = model.addVar(f"x{j}_{k}", vtype="I", lb=0, ub=2 if double else 1,
                                       obj=data["weight"] * data["matrix"][j][k])
    incident = [[] for _ in range(count)]
    for (j, k), var in edges.items():
        incident[j].append(var)
        incident[k].append(var)
    single_possible = kind != "path" and min_route_nodes(data) <= 1
    alone = []
    for j in range(count):
        degree = quicksum(incident[j])
        if kind == "path" and j in (data["start"], data["end"]):
            model.addCons(degree == 1)
            continue
        if single_possible and (kind == "free" or j == data["start"]):
            single = model.addVar(f"a{j}", vtype="B")
            model.addCons(single <= visit[j])
            alone.append(single)
            model.addCons(degree == 2 * visit[j] - 2 * single)
        else:
            model.addCons(degree == 2 * visit[j])
    if alone:
        model.addCons(quicksum(visit) + (count - 1) * quicksum(alone) <= count)
    if kind == "free":
        model.addCons(quicksum(visit) >= 1)
    for target in data["targets"]:
        if target.get("exactly_one"):
            model.addCons(quicksum(visit[node] for node, _ in target["cover"]) == 1)
            continue
        delta = target["delta"]
        requirement = math.inf if delta >= 1.0 else -math.log1p(-delta)
        rhs = 1.0 if math.isinf(requirement) else (
            1.0 - 1e-9 * max(1.0, requirement) / requirement)
        model.addCons(quicksum(c * visit[node] for node, c in coverage_row(target)) >= rhs)
    anchor = data["start"] if kind in ("path", "depot") else None

    def violated_sets(solution):
        value = lambda var: model.getSolVal(solution, var)
        parent = list(range(count))

        def find(node):
            while parent[node] != node:
                parent[node] = parent[parent[node]]
                node = parent[node]
            return node
        for (j, k), var in edges.items():
            if value(var) > 0.5:
                parent[find(j)] = find(k)
        visited = [j for j in range(count) if value(visit[j]) > 0.5]
        groups = {}
        for j in visited:
            groups.setdefault(find(j), []).append(j)
        if len(groups) <= 1:
            return []
        components = list(groups.values())
        if anchor is None:
            return components
        return [group for group in components if anchor not in group]

    def add_cut(members):
        inside = set(members)
        crossing = quicksum(var for (j, k), var in edges.items() if (j in inside) != (k in inside))
        if anchor is not None:
            for node in members:
                model.addCons(crossing >= 2 * visit[node], removable=True)
        else:
            outside = [j for j in range(count) if j not in inside]
            first = members[0]
            for node in outside:
                model.addCons(crossing >= 2 * (visit[first] + visit[node] - 1), removable=True)

    class Subtours(Conshdlr):
        def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason,
                      completely):
            if violated_sets(solution):
                return {"result": SCIP_RESULT.INFEASIBLE}
            return {"result": SCIP_RESULT.FEASIBLE}

        def consenfolp(self, constraints, nusefulconss, solinfeasible):
            sets = violated_sets(None)
            if not sets:
                return {"result": SCIP_RESULT.FEASIBLE}
            for members in sets:
                add_cut(members)
            return {"result": SCIP_RESULT.CONSADDED}

        def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
            if violated_sets(None):
                return {"result": SCIP_RESULT.INFEASIBLE}
            return {"result": SCIP_RESULT.FEASIBLE}

        def conslock(self, constraint, locktype, nlockspos, nlocksneg):
            for var in list(edges.values()) + visit:
                self.model.addVarLocks(var, nlockspos + nlocksneg, nlockspos + nlocksneg)

    handler = Subtours()
    model.includeConshdlr(handler, "subtours", "subtour elimination", chckpriority=-10,
                          needscons=False)
    return optimize_scip(model, time_limit, threads)


def ratio(peer: dict, engine: dict) -> str:
    value = peer["time"] / max(engine["time"], 1e-4)
    prefix = "" if peer["optimal"] else ">="
    return f"{prefix}{value:.1f}x"


def agrees(peer: dict, engine: dict) -> bool:
    if peer["objective"] is None or engine["objective"] is None:
        return True
    if not (peer["optimal"] and engine["status"] == "Optimal"):
        return True
    scale = max(abs(engine["objective"]), 1.0)
    return abs(peer["objective"] - engine["objective"]) <= AGREEMENT_TOLERANCE * scale


PEER_NAMES = {"highs": "HiGHS", "scip": "SCIP", "cpsat": "CP-SAT", "scip-lazy": "SCIP lazy"}


def summary_table(records: list[dict], peers: list[str]) -> str:
    """The README table: per peer its time (or, at the limit, its incumbent
    relative to the engine's objective) and the ratio peer / engine time."""
    lines = [
        "| instance | nodes | engine (s) | "
        + " | ".join(f"{PEER_NAMES[p]} (s) | {PEER_NAMES[p]} / engine" for p in peers) + " |",
        "|---|---:|---:|" + "---:|---:|" * len(peers),
    ]
    for record in records:
        engine = record["engine"]
        engine_cell = f"{engine['time']:.4f}"
        if engine["status"] != "Optimal":
            engine_cell += f" ({engine['status']})"
        cells = []
        for peer in peers:
            result = record[peer]
            value = result["time"] / max(engine["time"], 1e-4)
            if result["optimal"]:
                time_cell, ratio_cell = f"{result['time']:.3f}", f"{value:.1f}x"
            else:
                if result["objective"] is None:
                    time_cell = "limit, no solution"
                elif engine["objective"] is None:
                    time_cell = "limit"
                else:
                    excess = (result["objective"] - engine["objective"]) / max(
                        abs(engine["objective"]), 1e-9)
                    time_cell = f"limit, {100 * excess:+.1f}%"
                ratio_cell = f">= {value:.1f}x"
            if engine["status"] != "Optimal":
                ratio_cell = "-"
            cells.append(f"{time_cell} | {ratio_cell}")
        lines.append(f"| {record['instance']} | {record['nodes']} | {engine_cell} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="*", type=Path)
    parser.add_argument("--time-limit", type=float, default=60.0,
                        help="seconds per solver per instance (default 60)")
    parser.add_argument("--threads", type=int, default=1, help="threads per peer (default 1)")
    parser.add_argument("--scale", type=float, default=1e6,
                        help="CP-SAT integer scaling of the data (default 1e6)")
    parser.add_argument("--peers", default="highs,scip,cpsat",
                        help="comma-separated subset of highs,scip,cpsat,scip-lazy "
                        "(default highs,scip,cpsat)")
    parser.add_argument("--covertour", type=Path, default=default_binary(),
                        help="the covertour binary (default $CARGO_TARGET_DIR or target/release)")
    parser.add_argument("--max-nodes", type=int, default=None,
                        help="skip instances with more nodes than this")
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    parser.add_argument("--json", type=Path, help="write every measurement as JSON")
    parser.add_argument("--from-json", type=Path,
                        help="only print the summary table of an earlier --json file")
    args = parser.parse_args()
    if args.from_json:
        records = json.loads(args.from_json.read_text())
        present = [peer for peer in PEER_NAMES if peer in records[0]] if records else []
        print(summary_table(records, present), end="")
        return 0
    if not args.files:
        parser.error("give instance files (or --from-json FILE)")
    peers = [peer for peer in args.peers.split(",") if peer]
    unknown = set(peers) - set(PEER_NAMES)
    if unknown:
        parser.error(f"unknown peers: {', '.join(sorted(unknown))}")
    if not args.covertour.exists():
        parser.error(f"{args.covertour} does not exist: run cargo build --release first")

    header = "| instance | nodes | engine (s) | engine status |"
    rule = "|---|---:|---:|---|"
    for peer in peers:
        header += f" {peer} (s) | {peer} status | {peer} / engine |"
        rule += "---:|---|---:|"
    lines = [header, rule]
    print(header)
    print(rule)
    records = []
    disagreements = []
    with tempfile.TemporaryDirectory(prefix="covertour-peers-") as scratch:
        scratch = Path(scratch)
        for instance in args.files:
            label = instance.stem
            explicit = scratch / f"{label}.json"
            export(args.covertour, instance, "json", explicit)
            count = len(json.loads(explicit.read_text())["nodes"])
            if args.max_nodes is not None and count > args.max_nodes:
                print(f"skipping {label}: {count} nodes", file=sys.stderr)
                continue
            engine = run_engine(args.covertour, instance, args.time_limit)
            mps = scratch / f"{label}.mps"
            export(args.covertour, instance, "mps", mps)
            results = {}
            for peer in peers:
                if peer == "highs":
                    results[peer] = run_highs(mps, args.time_limit, args.threads)
                elif peer == "scip":
                    results[peer] = run_scip(mps, args.time_limit, args.threads)
                elif peer == "scip-lazy":
                    results[peer] = run_scip_lazy(explicit, args.time_limit, args.threads)
                else:
                    results[peer] = run_cpsat(explicit, args.time_limit, args.threads, args.scale)
                if not agrees(results[peer], engine):
                    disagreements.append(
                        f"{label}: {peer} {results[peer]['objective']} vs engine {engine['objective']}")
            line = f"| {label} | {count} | {engine['time']:.4f} | {engine['status']} |"
            for peer in peers:
                result = results[peer]
                line += f" {result['time']:.3f} | {result['status']} | {ratio(result, engine)} |"
            print(line, flush=True)
            lines.append(line)
            records.append({"instance": label, "nodes": count, "engine": engine, **results})
    if disagreements:
        print("\nobjectives that disagree:", file=sys.stderr)
        for item in disagreements:
            print(f"  {item}", file=sys.stderr)
    summary = summary_table(records, peers)
    print()
    print(summary, end="")
    if args.markdown:
        args.markdown.write_text(summary)
    if args.json:
        args.json.write_text(json.dumps(records, indent=1) + "\n")
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
