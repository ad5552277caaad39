"""Table of timing.sh's OUT/times.csv: per series the verdicts, median, 90th percentile and range
of the wall time, median CFD cells, per-preset medians, and each series' time over the first
series' environment by environment (median and range)."""
import csv
import statistics as st
import sys


def p90(v):
    v = sorted(v)
    k = 0.9 * (len(v) - 1)
    f = int(k)
    c = min(f + 1, len(v) - 1)
    return v[f] + (v[c] - v[f]) * (k - f)


rows = list(csv.DictReader(open(sys.argv[1])))
names = []
for r in rows:
    if r['series'] not in names:
        names.append(r['series'])
print('| series | n | converged | unsteady | capped | other | median s | p90 s | range s | median cells |')
print('|---|---|---|---|---|---|---|---|---|---|')
for s in names:
    r = [x for x in rows if x['series'] == s]
    t = [float(x['seconds']) for x in r]
    oc = [x['outcome'] for x in r]
    known = oc.count('converged') + oc.count('unsteady') + oc.count('capped')
    cells = [int(x['cells']) for x in r if x['cells'].isdigit()]
    print(f"| {s} | {len(r)} | {oc.count('converged')} | {oc.count('unsteady')} | "
          f"{oc.count('capped')} | {len(r) - known} | {st.median(t):.1f} | {p90(t):.1f} | "
          f"{min(t):.1f}-{max(t):.1f} | {st.median(cells) / 1000 if cells else 0:.0f}k |")
    for p in ['classic', 'cluttered', 'office']:
        tp = [float(x['seconds']) for x in r if x['preset'] == p]
        if tp:
            print(f"|   {p} | {len(tp)} | | | | | {st.median(tp):.1f} | | | |")
base = {(x['preset'], x['seed']): float(x['seconds']) for x in rows if x['series'] == names[0]}
for s in names[1:]:
    ratio = [float(x['seconds']) / base[(x['preset'], x['seed'])] for x in rows
             if x['series'] == s and (x['preset'], x['seed']) in base]
    if ratio:
        print(f"{s} / {names[0]}, environment by environment: median {st.median(ratio):.2f} x "
              f"({min(ratio):.2f}-{max(ratio):.2f}, {len(ratio)} environments)")
