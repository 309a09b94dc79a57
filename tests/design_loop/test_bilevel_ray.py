"""The Ray backend of the bi-level loop gives the process pool's results and survives a killed worker."""

from __future__ import annotations

import sys
from functools import partial
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="Ray is optional: pip install 'srl-gym[ray]'")

from design_loop.bilevel_config import BilevelConfig  # noqa: E402
from design_loop.executor import RayExecutor  # noqa: E402
from design_loop.run import BilevelStudy  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from test_bilevel import results, smoke_config  # noqa: E402


@pytest.fixture(scope="module")
def ray_local():
    # the workers import this checkout and the fault-injection helper beside this file
    path = f"{HERE.parents[1]}:{HERE}"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": {"PYTHONPATH": path}})
    yield
    ray.shutdown()


@pytest.mark.parametrize("mode", ["scripted", "conditioned"])
def test_ray_smoke_study_equals_the_process_pool_and_survives_a_killed_worker(ray_local, tmp_path, mode):
    from bilevel_faults import kill_once

    pool = BilevelStudy(BilevelConfig.load(smoke_config(tmp_path, mode, executor="process")), tmp_path / "pool",
                        log=lambda *_: None).run()
    extra = {"pretrained": pool.policies["sit_to_stand"][0]} if mode == "conditioned" else {}
    marker = tmp_path / "killed"
    study = BilevelStudy(BilevelConfig.load(smoke_config(tmp_path, mode, executor="ray", **extra)), tmp_path / "ray",
                         log=lambda *_: None, job_fn=partial(kill_once, marker=str(marker)))
    assert isinstance(study.executor, RayExecutor)
    res = study.run()
    assert marker.exists()  # one worker died mid-task; Ray re-ran its task
    assert res.failed == 0 and results(res.store_path) == results(pool.store_path)
    assert res.x_best.tolist() == pool.x_best.tolist()


def test_ray_stores_the_real_number_of_attempts(ray_local, tmp_path):
    from bilevel_faults import kill_once

    from design_loop.inner import InnerJob

    jobs = [InnerJob("sit_to_stand", "emg_reduction_pct", "scripted", x, "ppo", 0, 1_000_000, 1, ())
            for x in [(0.1, 0.4, 0.29, 0.21, 0.19), (0.25, 0.25, 0.25, 0.25, 0.0), (0.3, 0.3, 0.3, 0.3, 0.1)]]
    for retries, want in ((2, [1, 1, 2]), (0, [1, 1, 1])):
        got = {}
        ex = RayExecutor(2, max_retries=retries)
        ex.map(partial(kill_once, marker=str(tmp_path / f"killed{retries}")), jobs,
               lambda i, r, a, got=got: got.setdefault(i, (r, a)))
        ex.close()
        assert sorted(got) == [0, 1, 2] and sorted(a for _, a in got.values()) == want
        status = sorted(r["status"] for r, _ in got.values())
        if retries:  # the killed job ran twice and then succeeded (was stored as attempts=1 before)
            assert status == ["ok", "ok", "ok"]
        else:  # no retry left: stored as failed after its one attempt, with the reason
            assert status == ["failed", "ok", "ok"]
            assert "worker died 1 times" in next(r["reason"] for r, _ in got.values() if r["status"] == "failed")
