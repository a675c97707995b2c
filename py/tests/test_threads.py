"""Long Rust calls release the interpreter (py.detach): other Python threads run meanwhile."""

from __future__ import annotations

import threading
import time

import numpy as np

import goalgrasp
from conftest import data_file


def test_a_long_fit_lets_other_threads_run() -> None:
    # eight copies of the scene (2.5 M points, the same after the voxel grid): one call
    # long enough to watch (0.2-0.3 s here), however fast the fit itself gets
    cloud = np.tile(goalgrasp.read_cloud(data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd")), (8, 1))
    span: dict[str, float] = {}

    def work() -> None:
        span["start"] = time.perf_counter()
        goalgrasp.fit_superquadric(cloud, max_range=1.5)
        span["end"] = time.perf_counter()

    ticks: list[float] = []
    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    s, e = span["start"], span["end"]
    assert e - s > 0.05
    # ticks in the middle of the call: none if the interpreter were held throughout
    middle = [x for x in ticks if s + 0.3 * (e - s) < x < e - 0.1 * (e - s)]
    assert len(middle) >= 5, (len(middle), e - s)
