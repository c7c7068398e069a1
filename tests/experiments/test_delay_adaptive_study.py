"""The adaptive study's rows are the runs' own, whichever process runs them."""

from __future__ import annotations

from armlab.batch.runner import shared_pool
from armlab.experiments.delay_adaptive import AdaptiveStudyConfig, run_adaptive_study


def test_the_adaptive_study_on_a_pool_gives_the_rows_run_in_order():
    config = AdaptiveStudyConfig(delays=(0.5,), designs=("seed",), model_errors=(0.2,),
                                 adaptive=("none", "exact"))
    inline = run_adaptive_study(config)
    with shared_pool(2) as pool:
        pooled = run_adaptive_study(config, executor=pool)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]

    assert [r["adaptive"] for r in pooled] == ["none", "exact"]
    assert strip(pooled) == strip(inline)
