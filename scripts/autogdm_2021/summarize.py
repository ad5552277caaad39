"""Tables for scripts/autogdm_2021/compare.sh: each set's statistics (median and range over its
environments) and each controller's success with a 95 % Wilson interval."""
import csv
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from wilson import wilson  # noqa: E402

out = sys.argv[1]


def interval(k, n):
    p, lo, hi = wilson(k, n)
    return f"{p:.1f} [{lo:.1f}, {hi:.1f}]"


sets = [("AutoGDM published (the one layer its frames hold)", "stats-published.json",
         "report-published"),
        ("autogdm-2021 at the source's height", "stats-generated-source.json",
         "report-generated"),
        ("autogdm-2021 at the floor layer", "stats-generated-floor.json",
         "report-generated-floor"),
        ("autogdm-2021, --resample gaden, at the source's height",
         "stats-generated-gaden-source.json", "report-generated-gaden"),
        ("autogdm-2021, --resample gaden, floor layer", "stats-generated-gaden-floor.json",
         "report-generated-gaden-floor")]
keys = [("peak_ppm", "peak of the time-mean [ppm]", 0), ("p95_ppm", "95th pct [ppm]", 1),
        ("plume_m2", "area over 1 ppm [m^2]", 1), ("wind_median_ms", "wind median [m/s]", 2),
        ("wind_p90_ms", "wind p90 [m/s]", 2), ("wind_max_ms", "wind max [m/s]", 1),
        ("still_fraction", "still cells (< 0.01 m/s)", 2)]
print("| set | " + " | ".join(k[1] for k in keys) + " |")
print("|---|" + "---|" * len(keys))
for name, stats, _ in sets:
    s = json.load(open(f"{out}/{stats}"))["summary"]
    cells = []
    for key, _, digits in keys:
        v = s.get(key)
        cells.append("-" if v is None else
                     f"{v['median']:.{digits}f} ({v['min']:.{digits}f}-{v['max']:.{digits}f})")
    print(f"| {name} | " + " | ".join(cells) + " |")
print()
controllers = ["sniffy-bug:evolved", "sniffy-bug:manual", "random-walker"]
print("| set | " + " | ".join(controllers) + " |")
print("|---|" + "---|" * len(controllers))
for name, _, report in sets:
    runs = {}
    with open(f"{out}/{report}/runs.csv") as f:
        for row in csv.DictReader(f):
            if row["agent"] == "0" and row["controller"] in controllers:
                runs.setdefault(row["controller"], []).append(int(row["run_success"]))
    cells = [interval(sum(runs[c]), len(runs[c])) if c in runs else "-" for c in controllers]
    print(f"| {name} | " + " | ".join(cells) + " |")
