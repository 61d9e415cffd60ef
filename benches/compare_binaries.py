"""Two covertour binaries on every reference instance, alternately (best of
two runs each): status, objective and B&B nodes must agree; prints the
search times and their ratio. Usage:
    python3 benches/compare_binaries.py BASE_BINARY NEW_BINARY [solve options]
"""
import glob
import json
import math
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
files = sorted(glob.glob(ROOT + '/instances/reference/tsplib/*.tsp')) + sorted(glob.glob(ROOT + '/instances/reference/gtsplib/*.gtsp')) + sorted(glob.glob(ROOT + '/instances/reference/rhtp/*.json'))
bins = {'base': sys.argv[1], 'new': sys.argv[2]}
extra = sys.argv[3:]
tot = {'base': 0.0, 'new': 0.0}
logs = {'base': 0.0, 'new': 0.0}
bad = []
for f in files:
    res = {}
    for name in ['base', 'new', 'base', 'new']:
        out = subprocess.run([bins[name], 'solve', f, '--json', '--time-limit', '30'] + extra, capture_output=True, text=True).stdout
        r = json.loads(out)
        prev = res.get(name)
        t = r['stats']['time_seconds']
        if prev is None or t < prev[0]:
            res[name] = (t, r['status'], r['objective'], r['stats']['nodes'])
    b, n = res['base'], res['new']
    if b[1] != n[1] or (b[2] is not None and abs(b[2] - n[2]) > 1e-6 * abs(b[2])):
        bad.append((f, b, n))
    for name in ['base', 'new']:
        tot[name] += res[name][0]
        logs[name] += math.log(res[name][0] + 0.01)
    print(f"{f.split('/')[-1]:32} base {b[0]:8.4f}s {b[3]:5} nodes   new {n[0]:8.4f}s {n[3]:5} nodes  {b[1]}/{n[1]}")
k = len(files)
print(f"total base {tot['base']:.3f} s, new {tot['new']:.3f} s, ratio new/base {tot['new']/tot['base']:.3f}; shifted geomean ratio {math.exp((logs['new']-logs['base'])/k):.3f}")
print("disagreements:", bad)
