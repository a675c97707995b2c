#!/usr/bin/env python3
"""Prints the Markdown tables of docs/experiment/README.md from the four studies'
summary.json files (written by `goalgrasp experiment paper ... --out DIR`).

    python3 scripts/experiment_tables.py [docs/experiment]
"""

import json
import pathlib
import sys

STRATS = [
    ("mg-start", "m_g at start"),
    ("mg-goal", "m_g at goal"),
    ("mg-mean", "avg. m_g"),
    ("random", "random (control)"),
    ("generated", "generation order"),
]
# the paper's Tables I and II: path steps, planning time, success
PAPER = {
    1: {"mg-start": ("82.92", "2.17 s", "21.8/35"), "mg-goal": ("89.28", "2.218 s", "**33/35**"),
        "mg-mean": ("92.92", "2.29 s", "31.4/35")},
    2: {"mg-start": ("100.7", "4.7 s", "255/278"), "mg-goal": ("99.6", "4.49 s", "**275/278**"),
        "mg-mean": ("100.4", "3.83 s", "260/278")},
}


def load(root: pathlib.Path, name: str) -> dict:
    return json.loads((root / name / "summary.json").read_text())["strategies"]


def main() -> None:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "docs/experiment")
    for k, (one, both) in {1: ("table1", "bimanual-table1"), 2: ("table2", "bimanual-table2")}.items():
        a, b = load(root, one), load(root, both)
        print(f"Table {'I' if k == 1 else 'II'} (box; paper | ours)\n")
        print("| Metric Type | Path Steps | Planning Time | Success | | Path Steps | Planning Time (ms, mean / median) "
              "| Success (of feasible) | Success, both arms (of feasible) |")
        print("|---|---:|---:|---:|---|---:|---:|---:|---:|")
        for s, label in STRATS:
            p = PAPER[k].get(s, ("—", "—", "—"))
            x, y = a[s]["by_object"]["box"], b[s]["by_object"]["box"]
            print(f"| {label} | {p[0]} | {p[1]} | {p[2]} | | {x['path_steps']:.1f} | "
                  f"{x['plan_time_ms']:.1f} / {x['plan_time_median_ms']:.1f} | "
                  f"{x['first_success']:.1f}/{x['feasible']} | {y['first_success']:.1f}/{y['feasible']} |")
        print()
    for k, (one, both) in {1: ("table1", "bimanual-table1"), 2: ("table2", "bimanual-table2")}.items():
        print(f"Table {'I' if k == 1 else 'II'} setting, all objects:\n")
        print("| object | arms | scenarios | feasible | " + " | ".join(l for _, l in STRATS) + " |")
        print("|---|---|---:|---:|" + "---:|" * len(STRATS))
        for arms, name in (("right", one), ("both", both)):
            st = load(root, name)
            for obj in ("box", "can", "ovoid"):
                first = st["mg-goal"]["by_object"][obj]
                cells = " | ".join(f"{st[s]['by_object'][obj]['first_success']:.1f}" for s, _ in STRATS)
                print(f"| {obj} | {arms} | {first['scenarios']} | {first['feasible']} | {cells} |")
        print()
    for name in ("table1", "table2", "bimanual-table1", "bimanual-table2"):
        d = json.loads((root / name / "summary.json").read_text())
        print(f"{name}: wall {d['wall_s']:.0f} s, load {d['load_average']}, workers {d['workers']}, {d['cpu']}")


if __name__ == "__main__":
    main()
