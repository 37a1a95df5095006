#!/usr/bin/env python3
"""The failure-injection matrix: every fault the sim injects × flight phase × seeds, through the default mission.

scripts/fault_matrix.py [--quick] [--seeds N | --seed-list S ...] [--workers N | --scheduler ADDRESS|local]
                        [--out DIR] [--graph N]

Each case flies the default mission (trajectory guidance, lqr_d_td on the RIEKF) in process, on the graph's cores,
with one fault injected at the start of a phase (pad 1.0 s, ascent liftoff+0.5, coast ascent_burnout+0.3, descent
apogee+0.5, landing burn landing_ignition+0.1; landing-motor faults once; node faults nav/guidance/control NaN for
0.5 s or killed). --quick: each sensor and node fault in one phase and the motor faults, one seed (a few minutes).
--graph N also flies N of the cases through the node graph, and the node stalls (wall-clock faults, graph only), and
checks that each bag holds every message the sim published (bag_incomplete). Writes DIR/matrix.md (verdict per
fault and phase, detection latency), DIR/results.json (every case) and DIR/summary.json ({"cases", "completed",
"hung", "nan_commands", "bag_incomplete", "landed"}); prints the table and the summary. docs/faults.md reads it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.campaign import faults as matrix  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a representative subset (one phase per fault, one seed)")
    s = ap.add_mutually_exclusive_group()
    s.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (default 2; --quick: 1)")
    s.add_argument("--seed-list", type=int, nargs="+", default=None)
    ap.add_argument("--sensors", default="gyro,accel,baro,range", help="comma-separated sensors to fault")
    w = ap.add_mutually_exclusive_group()
    w.add_argument("--workers", type=int, default=None, help="process-pool size (0: in this process)")
    w.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'local'")
    ap.add_argument("--out", default=None, help="output directory (default runs/fault_matrix-<time>)")
    ap.add_argument(
        "--graph", type=int, default=0, metavar="N", help="also fly N cases (spread over the list) through the graph"
    )
    a = ap.parse_args(argv)
    n = a.seeds if a.seeds is not None else (1 if a.quick else 2)
    seeds = a.seed_list if a.seed_list is not None else list(range(n))
    sensors = [x.strip() for x in a.sensors.split(",") if x.strip()]
    bad = [x for x in sensors if x not in matrix.DETECTORS]
    if bad:
        print(f"fault_matrix.py: unknown sensor(s) {bad}; choose from {sorted(matrix.DETECTORS)}", file=sys.stderr)
        return 2
    cases = matrix.cases(seeds, quick=a.quick, sensors=sensors)
    t0 = time.time()
    results = matrix.run_matrix(cases, workers=a.workers, scheduler=a.scheduler)
    out = _Path(a.out) if a.out else _Path("runs") / time.strftime("fault_matrix-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    if a.graph > 0:  # a subset through the graph, one at a time (each run has its domain and processes)
        step = max(1, len(cases) // a.graph)
        # the stalls on the first seed only: a wall-clock fault, whose outcome the seed changes little
        for i, c in enumerate(cases[::step][: a.graph] + matrix.graph_cases(seeds[:1], quick=a.quick)):
            r = matrix.run_graph_case(c, out / "graph" / f"{i:03d}")
            print(
                f"graph {c.spec} seed {c.seed}: {r['verdict']}, bag {'INCOMPLETE' if r['bag_incomplete'] else 'whole'}"
            )
            results.append(r)
    summ = matrix.summary(results)
    tab = matrix.table(results)
    (out / "results.json").write_text(json.dumps(results, indent=1))
    (out / "summary.json").write_text(json.dumps(summ, indent=1))
    (out / "matrix.md").write_text(tab + "\n")
    print(tab)
    print(f"\n{json.dumps(summ)}  ({time.time() - t0:.0f} s)\nresults  {out}")
    return 0 if summ["completed"] == summ["cases"] and summ["nan_commands"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
