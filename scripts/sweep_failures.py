#!/usr/bin/env python3
"""The failure names of a dual-arm sweep's executions, from its unit fragments.

    python3 scripts/sweep_failures.py SWEEP_OUT

A sweep's runs.csv holds each execution's success and numbers; what failed is in the study's
own fragments (SWEEP_OUT/.units/<variant>-s<seed>/trial-*.json, kept until the folder is
removed). This writes SWEEP_OUT/failures.csv, one row per execution: the variant and its swept
values (from variants.csv), seed, trial, execution, success, the judge's failure names, and the
trial's correction rounds, whether it was capped and what each round's check showed; and prints
the failure names counted per variant.
"""

import csv
import json
import sys
from collections import Counter
from pathlib import Path


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    units = out / ".units"
    if not units.is_dir():
        print(f"{units} does not exist: run the sweep again (its fragments are gone)", file=sys.stderr)
        return 2
    values = {}
    with open(out / "variants.csv") as f:
        r = csv.DictReader(f)
        keys = [k for k in r.fieldnames if k not in ("variant", "label", "metric", "kind", "n", "mean", "sd",
                                                      "ci95_low", "ci95_high", "ci_method")]
        for row in r:
            values[row["variant"]] = [row[k] for k in keys]
    rows = []
    for d in sorted(p for p in units.iterdir() if p.is_dir()):
        variant, seed = d.name.rsplit("-s", 1)
        for f in sorted(d.glob("*.json")):
            frag = json.loads(f.read_text())
            t = frag.get("trial", {})
            for e in frag.get("executions", []):
                rows.append([variant, *values.get(variant, [""] * len(keys)), seed, e["trial"], e["execution"],
                             str(e["success"]).lower(), e["failures"], t.get("correction_rounds"),
                             str(t.get("capped")).lower(), t.get("round_failures", "")])
    with open(out / "failures.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", *keys, "seed", "trial", "execution", "success", "failures", "correction_rounds",
                    "capped", "round_failures"])
        w.writerows(rows)
    for v in sorted({r[0] for r in rows}):
        mine = [r for r in rows if r[0] == v]
        names = Counter(n for r in mine for n in (r[-4].split("+") if r[-4] else []))
        ok = sum(r[-5] == "true" for r in mine)
        print(v, dict(zip(keys, values.get(v, []))), f"{ok}/{len(mine)}", dict(names.most_common()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
