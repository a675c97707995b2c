#!/usr/bin/env python3
"""EMS (Liu et al., CVPR 2022, "Robust and Accurate Superquadric Recovery: a
Probabilistic Approach") on the clouds of `ems_compare write DIR`.

EMS's own Python code is used as it is, from a copy fetched beside the project
(github.com/bmlklwx/EMS-superquadric_fitting, never committed here); its plotting
module (mayavi) is not needed for recovery and is replaced by an empty module,
and NumPy's removed `np.int` alias, which it uses, is restored.
Writes DIR/ems.json: per cloud, the recovered scale, exponents, pose (4x4,
object -> cloud frame) and the wall time of EMS_recovery (numba compiled before
timing: one warm-up call).

    python scripts/peer_ems.py DIR --ems PATH/TO/EMS-superquadric_fitting/Python/src
(needs numpy, scipy, numba)
"""

import argparse
import json
import pathlib
import sys
import time
import types

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--ems", type=pathlib.Path, required=True, help="EMS's Python/src directory")
    args = ap.parse_args()
    sys.path.insert(0, str(args.ems))
    sys.modules["EMS.utilities"] = types.ModuleType("EMS.utilities")  # mayavi/plyfile: plotting only
    if not hasattr(np, "int"):
        np.int = int  # type: ignore[attr-defined]  # EMS predates NumPy 1.24, which removed the alias
    from EMS.EMS_recovery import EMS_recovery  # noqa: E402

    truth = json.loads((args.dir / "truth.json").read_text())
    EMS_recovery(np.load(args.dir / truth[0]["cloud"]))  # numba JIT
    out = []
    for t in truth:
        pts = np.load(args.dir / t["cloud"])
        t0 = time.perf_counter()
        sq, _ = EMS_recovery(pts)
        ms = (time.perf_counter() - t0) * 1e3
        pose = np.eye(4)
        pose[:3, :3] = sq.RotM
        pose[:3, 3] = sq.translation
        out.append({"cloud": t["cloud"], "scale": sq.scale.tolist(), "epsilon": sq.shape.tolist(),
                    "pose": pose.tolist(), "time_ms": ms})
        print(f"{t['cloud']}: {ms:.1f} ms, scale {np.round(sq.scale, 4)}, eps {np.round(sq.shape, 3)}")
    (args.dir / "ems.json").write_text(json.dumps(out))


if __name__ == "__main__":
    main()
