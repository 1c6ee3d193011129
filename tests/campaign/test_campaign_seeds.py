"""Seeds in campaigns: ``seeds = N`` in the sweep, per-seed and pooled rows with n_eff and converged."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from campaign_util import cli, output_dir
from pdsim.campaign import spec
from pdsim.campaign.errors import CampaignError

TEXT = """
[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
periods = 30
transient = 5
samples_per_period = 50
settle_s = 0.002
settle_check = false
seed = 4
[sweep]
accel_g = [2.0, 3.0]
seeds = 3
"""


def test_seeds_in_the_sweep_are_consecutive_replicas(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TEXT)
    campaign, points = spec.load(path)
    assert [p.config.seed for p in points] == [4, 5, 6, 4, 5, 6]
    path.write_text(TEXT + "seed = [1, 2]\n")
    with pytest.raises(CampaignError, match="not both"):
        spec.load(path)
    path.write_text(TEXT.replace("seeds = 3", "seeds = 0"))
    with pytest.raises(CampaignError, match="sweep.seeds"):
        spec.load(path)


@pytest.mark.engine
def test_collect_writes_per_seed_and_pooled_rows(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TEXT)
    assert cli("campaign", "run", str(path), "--workers", "2").returncode == 0
    out = cli("campaign", "collect", str(path))
    assert out.returncode == 0, out.stderr
    frame = pd.read_csv(output_dir(path) / "s.csv")
    runs, pooled = frame[frame["row"] == "run"], frame[frame["row"] == "pooled"]
    assert len(runs) == 6 and len(pooled) == 2
    for col in ("n_eff_m", "n_eff_eta", "converged", "equilibration_period"):
        assert col in frame.columns
    from pdsim.analysis.pooling import pooled_runs, small_sample_factor

    for accel, row in pooled.set_index("accel_g").iterrows():
        # the one pooling rule: the steady seeds (all of them from four on; fewer only if converged)
        seeds = pd.DataFrame(pooled_runs(runs[runs["accel_g"] == accel].to_dict("records")))
        assert row["seeds"] == 3
        if seeds.empty:
            assert pd.isna(row["m_over_mp"])
            continue
        n = len(seeds)
        assert row["m_over_mp"] == pytest.approx(seeds["m_over_mp"].mean())
        if n > 1:
            assert row["m_over_mp_seed_err"] == pytest.approx(seeds["m_over_mp"].std(ddof=1) / np.sqrt(n)
                                                              * small_sample_factor(n))
        assert row["m_over_mp_pooled_err"] == pytest.approx(np.sqrt((seeds["m_over_mp_err"] ** 2).sum()) / n)
        assert row["m_over_mp_err"] == pytest.approx(np.nanmax([row["m_over_mp_seed_err"], row["m_over_mp_pooled_err"]]))
    status = cli("campaign", "status", str(path))
    assert "not converged" in status.stdout  # 30-period runs: too few independent periods


@pytest.mark.engine
def test_reanalyse_brings_old_results_up_to_date(tmp_path):
    import json

    path = tmp_path / "s.toml"
    path.write_text(TEXT.replace("seeds = 3", "seeds = 1"))
    assert cli("campaign", "run", str(path), "--workers", "2").returncode == 0
    runs = sorted((output_dir(path) / "runs").iterdir())
    before = {r.name: json.loads((r / "result.json").read_text()) for r in runs}
    for r in runs:  # as an older pdsim wrote them: no correlation-aware fields
        old = dict(before[r.name])
        for name in ("n_eff_m", "converged", "measured_accel_g_err"):
            old.pop(name)
        (r / "result.json").write_text(json.dumps(old))
    out = cli("campaign", "reanalyse", str(path))
    assert out.returncode == 0 and "2 finished runs reanalysed" in out.stdout, out.stderr
    for r in runs:
        assert json.loads((r / "result.json").read_text()) == before[r.name]
    assert cli("campaign", "verify", str(path)).returncode == 0
