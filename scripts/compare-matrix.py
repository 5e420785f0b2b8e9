#!/usr/bin/env python3
"""Compares two `lightseek-lab matrix` runs scenario by scenario (e.g. --stack bare against the
default full stack): settled in one and not the other, and the settle-time differences.
Usage: compare-matrix.py A/matrix.json B/matrix.json [--csv OUT.csv]"""
import json
import statistics
import sys


def key(run):
    return tuple(sorted((k, str(v)) for k, v in run["spec"].items()))


def main():
    argv = sys.argv[1:]
    csv_out = None
    if "--csv" in argv:
        i = argv.index("--csv")
        csv_out = argv[i + 1] if i + 1 < len(argv) else sys.exit(__doc__)
        argv = argv[:i] + argv[i + 2:]
    args = argv
    if len(args) != 2:
        sys.exit(__doc__)
    a, b = (json.load(open(p)) for p in args)
    ra = {key(r): r for r in a["runs"]}
    rb = {key(r): r for r in b["runs"]}
    if ra.keys() != rb.keys():
        sys.exit("the two matrices ran different scenarios")
    only_a = [k for k in ra if ra[k]["settle_s"] is not None and rb[k]["settle_s"] is None]
    only_b = [k for k in ra if ra[k]["settle_s"] is None and rb[k]["settle_s"] is not None]
    diffs = sorted(rb[k]["settle_s"] - ra[k]["settle_s"] for k in ra
                   if ra[k]["settle_s"] is not None and rb[k]["settle_s"] is not None)
    n = len(diffs)
    print(f"{a.get('runner', 'A')} vs {b.get('runner', 'B')}: {len(ra)} scenarios")
    for name, m in (("A", a), ("B", b)):
        settled = sum(1 for r in m["runs"] if r["settle_s"] is not None)
        far = max((r["found_max_distance_m"] or 0.0) for r in m["runs"])
        print(f"  {name} ({m.get('runner', '?')}): settled {settled}, farthest while found {far:.3f} m")
    print(f"  settled only in A: {len(only_a)}, only in B: {len(only_b)}")
    for k in only_a + only_b:
        print("   ", dict(k), ra[k]["settle_s"], rb[k]["settle_s"])
    if n:
        q = lambda p: diffs[min(n - 1, int(p * n))]
        print(f"  settle time B - A over {n} runs settled in both: median {statistics.median(diffs):+.3f} s, "
              f"p5 {q(0.05):+.2f}, p95 {q(0.95):+.2f}, min {diffs[0]:+.1f}, max {diffs[-1]:+.1f}; "
              f"within 0.5 s: {sum(1 for d in diffs if abs(d) < 0.5) / n:.1%}")
    if csv_out:
        with open(csv_out, "w") as f:
            names = [k for k, _ in next(iter(ra))]
            f.write(",".join(names) + ",settle_a_s,settle_b_s,final_a_m,final_b_m\n")
            for k in sorted(ra):
                cell = lambda v: "" if v is None else f"{v:.3f}"
                f.write(",".join(v for _, v in k) + f",{cell(ra[k]['settle_s'])},{cell(rb[k]['settle_s'])},"
                        f"{ra[k]['final_distance_m']:.4f},{rb[k]['final_distance_m']:.4f}\n")


if __name__ == "__main__":
    main()
