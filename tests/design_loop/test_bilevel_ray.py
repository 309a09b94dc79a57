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
