#!/usr/bin/env python3
"""Writes the GTSPLIB version of EUC_2D TSPLIB files.

Clustering rule of Fischetti, Salazar-Gonzalez and Toth (1997), as documented
in instances/reference/README.md: m = ceil(n / 5) centres; the first centre is
the node farthest from node 1, each next one the node farthest from all
centres chosen so far (ties to the lowest index); every node joins its
nearest centre (ties to the earliest centre); clusters are
numbered in the order of their smallest node. Distances are the TSPLIB
EUC_2D ones, nint(Euclidean).

Usage: make_gtsp.py FILE.tsp... (writes <m><name>.gtsp beside each file)
"""

import math
import sys
from pathlib import Path


def read_euc_2d(path):
    """Returns (name, header lines, coordinates) of an EUC_2D TSPLIB file."""
    header, coords, in_coords, name = [], [], False, None
    for line in path.read_text().splitlines():
        text = line.strip()
        if not text or text == "EOF":
            continue
        if text.startswith("NODE_COORD_SECTION"):
            in_coords = True
            continue
        if in_coords:
            fields = text.split()
            coords.append((float(fields[1]), float(fields[2])))
            continue
        key, _, value = text.partition(":")
        key, value = key.strip(), value.strip()
        if key == "NAME":
            name = value
        if key == "EDGE_WEIGHT_TYPE" and value != "EUC_2D":
            sys.exit(f"error: {path}: EDGE_WEIGHT_TYPE {value} is not EUC_2D")
        header.append((key, value))
    if name is None:
        sys.exit(f"error: {path}: no NAME line")
    return name, header, coords


def distance(a, b):
    return int(math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) + 0.5)


def clusters(coords):
    """Returns the clusters (lists of 0-based nodes), ordered by smallest member."""
    n = len(coords)
    m = math.ceil(n / 5)
    first = max(range(n), key=lambda v: (distance(coords[0], coords[v]), -v))
    centres = [first]
    nearest = [distance(coords[first], coords[v]) for v in range(n)]
    while len(centres) < m:
        nxt = max(range(n), key=lambda v: (nearest[v], -v))
        centres.append(nxt)
        nearest = [min(nearest[v], distance(coords[nxt], coords[v])) for v in range(n)]
    members = [[] for _ in centres]
    for v in range(n):
        best = min(range(m), key=lambda c: (distance(coords[centres[c]], coords[v]), c))
        members[best].append(v)
    return sorted(members, key=min)


def main():
    for argument in sys.argv[1:]:
        path = Path(argument)
        name, header, coords = read_euc_2d(path)
        members = clusters(coords)
        out = [f"NAME: {len(members)}{name}", "TYPE: GTSP",
               f"COMMENT: regenerated from TSPLIB {name} (farthest-point clustering, "
               "instances/tsplib/make_gtsp.py)",
               f"GTSP_SETS: {len(members)}", f"DIMENSION : {len(coords)}",
               "EDGE_WEIGHT_TYPE : EUC_2D", "NODE_COORD_SECTION"]
        text = path.read_text().splitlines()
        start = next(i for i, l in enumerate(text) if l.strip().startswith("NODE_COORD_SECTION"))
        out += [l.strip() for l in text[start + 1:] if l.strip() and l.strip() != "EOF"]
        out.append("GTSP_SET_SECTION:")
        for index, cluster in enumerate(members, start=1):
            out.append(" ".join([str(index)] + [str(v + 1) for v in cluster] + ["-1"]))
        out.append("EOF")
        target = path.with_name(f"{len(members)}{name}.gtsp")
        target.write_text("\n".join(out) + "\n")
        print(target)


if __name__ == "__main__":
    main()
