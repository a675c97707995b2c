"""The paper's study (`goalgrasp experiment paper`) as many independent Ray tasks.

Starts a local Ray cluster with ``--workers`` CPUs, splits the scenarios into
chunks, runs each chunk as one task calling the ``goalgrasp`` CLI with
``--scenario I,J,...`` (one thread per task), and gathers every task's
``trials.csv`` into one CSV in scenario order. A scenario's rows depend only on
the seeds, never on which task ran it, so the gathered CSV equals the
single-process run's row for row (the ``plan_time_ms`` column, a wall-clock
measurement, aside).

    pip install ray
    cargo build --release
    python3 examples/ray_study.py --workers 2 --rotations --out out/ray_study.csv

Flags after ``--`` go to ``goalgrasp experiment paper`` as they are (``--object``,
``--arm``, ``--runs``, ``--seed``, ``--max-grasps``).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def find_binary(explicit: str | None = None) -> str:
    """The goalgrasp CLI: ``--bin``, ``$GOALGRASP_BIN``, target/release, target/debug, PATH."""
    candidates = [explicit, os.environ.get("GOALGRASP_BIN")]
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    candidates += [str(target / "release" / "goalgrasp"), str(target / "debug" / "goalgrasp")]
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return c
    found = shutil.which("goalgrasp")
    if found:
        return found
    raise SystemExit("no goalgrasp binary: build it (cargo build --release) or pass --bin")


def study_flags(rotations: bool, extra: list[str]) -> list[str]:
    return (["--rotations"] if rotations else []) + list(extra)


def list_scenarios(binary: str, flags: list[str]) -> list[dict]:
    """The study's scenarios, as the CLI numbers them."""
    out = subprocess.run(
        [binary, "experiment", "paper", *flags, "--list"],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


def run_chunk(binary: str, flags: list[str], indices: list[int]) -> tuple[list[str], list[list[str]]]:
    """Runs one chunk of scenarios in this process; returns the CSV header and rows."""
    with tempfile.TemporaryDirectory(prefix="goalgrasp-ray-") as tmp:
        subprocess.run(
            [
                binary, "experiment", "paper", *flags,
                "--scenario", ",".join(str(i) for i in indices),
                "--workers", "1", "--json", "--out", tmp,
            ],
            check=True,
            capture_output=True,
            text=True,
        )
        with open(Path(tmp) / "trials.csv", newline="") as f:
            rows = list(csv.reader(f))
    return rows[0], rows[1:]


def chunks(indices: list[int], size: int) -> list[list[int]]:
    return [indices[i : i + size] for i in range(0, len(indices), size)]


def run_on_ray(
    binary: str,
    flags: list[str],
    indices: list[int],
    workers: int,
    chunk: int,
) -> tuple[list[str], list[list[str]]]:
    """Runs the chunks as Ray tasks on a local cluster of ``workers`` CPUs; gathers in order."""
    import ray

    here = str(Path(__file__).resolve().parent)
    path = os.pathsep.join(p for p in [here, os.environ.get("PYTHONPATH", "")] if p)
    ray.init(
        num_cpus=workers,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
        # the workers import this module to run `run_chunk`
        runtime_env={"env_vars": {"PYTHONPATH": path}},
    )
    try:
        task = ray.remote(num_cpus=1)(run_chunk)
        refs = [task.remote(binary, flags, c) for c in chunks(indices, chunk)]
        results = ray.get(refs)
    finally:
        ray.shutdown()
    header = results[0][0] if results else []
    rows = [r for _, rs in results for r in rs]
    for h, _ in results:
        if h != header:
            raise RuntimeError("tasks disagree on the CSV header")
    return header, rows


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1 :]
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--workers", type=int, default=2, help="CPUs of the local Ray cluster")
    p.add_argument("--rotations", action="store_true", help="experiment 2 (start yawed)")
    p.add_argument("--scenarios", default="", help="comma-separated scenario indices (default: all)")
    p.add_argument("--chunk", type=int, default=4, help="scenarios per Ray task")
    p.add_argument("--bin", default=None, help="the goalgrasp CLI")
    p.add_argument("--out", default="out/ray_study.csv", help="gathered CSV")
    a = p.parse_args(argv)
    binary = find_binary(a.bin)
    flags = study_flags(a.rotations, extra)
    if a.scenarios:
        indices = [int(s) for s in a.scenarios.split(",") if s]
    else:
        indices = [s["index"] for s in list_scenarios(binary, flags)]
    header, rows = run_on_ray(binary, flags, indices, a.workers, max(1, a.chunk))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    print(f"{len(indices)} scenarios, {len(rows)} trials on {a.workers} Ray workers -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
