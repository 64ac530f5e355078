#!/usr/bin/env python3
"""A Markdown table from `marcopolo compare --json` output, for the results pages.

    python3 scripts/results_table.py compare.json [--names "label=name" ...] [--differences]

Columns: capture rate, by pursuer, detected >= 1 / >= k-1 / >= k, time to capture,
investigations per run (success), distance per sensor; means +/- 95% half-widths as
compare computes them. --differences prints the paired differences from the baseline.
"""
import argparse
import json

COLUMNS = [
    ("capture rate", "capture_rate", 3),
    ("by pursuer", "captures_by_pursuer", 3),
    ("detected ≥ 1", "detected_1", 3),
    ("≥ k−1", "detected_k_minus_1", 3),
    ("≥ k", "detected_k", 3),
    ("time to capture (s)", "time_to_capture", 0),
    ("distance (m)", "distance_per_sensor", 0),
]


def cell(e, digits):
    if e is None:
        return "–"
    hw = e.get("half_width")
    mean = f"{e['mean']:.{digits}f}"
    return mean if hw is None else f"{mean} ± {hw:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--names", nargs="*", default=[], help="label=name renames")
    ap.add_argument("--differences", action="store_true")
    args = ap.parse_args()
    d = json.load(open(args.json))
    # "label=name": the label may hold "=" itself, the name may not.
    names = dict(n.rsplit("=", 1) for n in args.names)
    header = ["variant"] + [c[0] for c in COLUMNS] + ["investigations (success)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    rows = d["differences"] if args.differences else d["variants"]
    for v in rows:
        m = v["metrics"]
        inv = m.get("investigations")
        succ = m.get("investigation_success")
        inv_cell = "–" if inv is None else f"{inv['mean']:.2f}"
        if succ is not None:
            inv_cell += f" ({cell(succ, 2)})"
        cells = [cell(m.get(key), digits) for _, key, digits in COLUMNS]
        print("| " + " | ".join([names.get(v["label"], v["label"])] + cells + [inv_cell]) + " |")
    if "front" in d and not args.differences:
        print()
        print("front:", ", ".join(names.get(f["label"], f["label"]) for f in d["front"]))


if __name__ == "__main__":
    main()
