"""The report names the points of an ensemble campaign that stopped at the seed cap."""

import numpy as np
import pandas as pd

from pdsim.analysis import ensemble
from pdsim.studies.paper import seed_caps
from pdsim.studies.paper.study import Source, Study


def _runs(point, confinement, accel, values, error):
    return [{"key": f"{point}{i}", "point": point, "source": "fig", "confinement": confinement,
             "target_accel_g": accel, "seed": i + 1, "valid": True, "converged": True, "equilibration_period": 0,
             "transient_periods": 10, "n_periods": 40, "m_over_mp": v, "m_over_mp_err": error,
             "eta_over_mass_ratio": 0.5, "eta_over_mass_ratio_err": 0.001} for i, v in enumerate(values)]


def test_points_at_the_cap_are_named_with_the_error_they_stopped_at():
    rng = np.random.default_rng(3)
    tight = _runs("a", "q1d", 4.0, 0.2 + 0.002 * rng.standard_normal(4), 0.002)  # reaches +-0.01
    loose = _runs("b", "3d", 6.0, 0.2 + 0.05 * rng.standard_normal(12), 0.002)  # 12 seeds, far from it
    target = ensemble.Target(error=0.01, max_seeds=12)
    study = Study(pd.DataFrame(tight + loose), (Source("fig", "a figure", None, target),
                                               Source("plain", "no ensemble", None)))
    [line] = seed_caps.lines(study)
    assert line.startswith("fig (m/m_p to ±0.01 from 4–12 seeds): 1 of 2 points reached it; 1 stopped at the cap: 3D 6 g (±0.0")
    assert "12 of 12 seeds pooled" in line
    # four loose seeds of a campaign not yet done: short of the target, not at the cap
    study = Study(pd.DataFrame(loose[:4]), study.sources)
    [line] = seed_caps.lines(study)
    assert "0 of 1 points reached it; 1 short of it, with more seeds to run: 3D 6 g" in line and "cap" not in line


def test_a_campaign_without_a_target_says_nothing():
    study = Study(pd.DataFrame(_runs("a", "q1d", 4.0, [0.2, 0.3], 0.01)), (Source("fig", "f", None),))
    assert seed_caps.lines(study) == []
