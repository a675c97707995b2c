"""examples/ray_study.py on a local 2-worker Ray cluster gives the single-process rows.

Run: python3 -m pytest -p no:cacheprovider examples/test_ray_study.py
(needs `pip install ray` and a built goalgrasp CLI; $GOALGRASP_BIN or target/).
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import ray_study  # noqa: E402

# a near cell, a far cell across the table, the goal cell, a yawed far corner
SCENARIOS = [0, 6, 17, 34 + 35 * 3]
FLAGS = ["--rotations", "--runs", "2"]


def single_process(binary: str, tmp: Path) -> tuple[list[str], list[list[str]]]:
    subprocess.run(
        [
            binary, "experiment", "paper", *FLAGS,
            "--scenario", ",".join(map(str, SCENARIOS)),
            "--workers", "2", "--json", "--out", str(tmp),
        ],
        check=True,
        capture_output=True,
    )
    with open(tmp / "trials.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def strip_timing(header: list[str], rows: list[list[str]]) -> list[list[str]]:
    k = header.index("plan_time_ms")
    return [r[:k] + r[k + 1 :] for r in rows]


def test_ray_rows_equal_single_process(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    binary = ray_study.find_binary()
    flags = ray_study.study_flags(True, FLAGS[1:])
    listed = ray_study.list_scenarios(binary, flags)
    assert len(listed) == 280
    assert listed[SCENARIOS[-1]]["yaw_step"] == 3
    header, rows = ray_study.run_on_ray(binary, flags, SCENARIOS, workers=2, chunk=1)
    h1, rows1 = single_process(binary, tmp_path / "single")
    assert header == h1
    assert len(rows) == len(SCENARIOS) * 5 * 2
    assert [int(r[0]) for r in rows[:: 5 * 2]] == SCENARIOS
    assert strip_timing(header, rows) == strip_timing(h1, rows1)
    # every trial planned something in these scenarios, and the runs used different seeds
    seeds = {r[header.index("seed")] for r in rows}
    assert len(seeds) == len(SCENARIOS) * 2


def test_main_writes_the_gathered_csv(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    out = tmp_path / "gathered.csv"
    assert ray_study.main(["--workers", "2", "--scenarios", "3,4", "--chunk", "1", "--out", str(out), "--", "--runs", "1"]) == 0
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "scenario"
    assert [r[0] for r in rows[1:]] == ["3"] * 5 + ["4"] * 5
