"""relative_rms.py A B: relative RMS difference of two environments' exported winds (wind.h5, the
mean over its frames) over A's free cells, |u_A - u_B| RMS over |u_B| RMS, and the largest local
difference; with each solve's verdict, CFD cells and iterations (status.json)."""
import json
import sys

import h5py
import numpy as np


def load(d):
    with h5py.File(d + '/wind.h5', 'r') as f:
        return f['wind'][()].mean(axis=0), f['occupancy'][()]


def verdict(d):
    a = json.load(open(d + '/status.json'))['attempts'][-1]
    return f"{a['outcome']} {a['cfd_cells']} cells {a['iterations']} it"


a, b = sys.argv[1], sys.argv[2]
wa, occ = load(a)
wb, _ = load(b)
free = occ == 0
da, db = wa[free], wb[free]
rel = np.sqrt(((da - db) ** 2).sum(1).mean()) / np.sqrt((db ** 2).sum(1).mean())
worst = np.sqrt(((da - db) ** 2).sum(1)).max()
print(f"[{verdict(a)} | {verdict(b)}] {a} vs {b}: relative RMS {100 * rel:.1f} %  "
      f"max |du| {worst:.2f} m/s")
