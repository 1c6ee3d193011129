"""design check on a force-driven campaign: each point's prediction under its force, and a point whose seeds
were not pooled reported as not measured rather than as a disagreement."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from pdsim.design import check, response, surrogate
from tests.paths import ROOT

SURFACE = ROOT / "docs" / "results" / "design" / "glass_surface.json"


@pytest.mark.slow
def test_a_force_driven_point_is_predicted_under_its_force():
    surface = surrogate.load(SURFACE)
    primary = response.primary_of(surface.damper["primary"])
    expected = response.predict(surface, primary, [31.0], 0.3, "force").dropna(subset=["accel_g"])
    assert len(expected)
    a = float(expected["accel_g"].iloc[0])
    measured = pd.DataFrame({"force_N": [0.3, 0.3], "frequency_hz": [31.0, 33.0], "measured_accel_g": [a, math.nan],
                             "measured_accel_g_err": [0.01, math.nan], "harmonics_share": [0.01, math.nan],
                             "steady_note": ["", ""]})
    assert check.excitation_of(measured) == "force"
    table = check.compare(surface, primary, measured)
    assert table["predicted_accel_g"].iloc[0] == pytest.approx(a, rel=1e-9)
    assert bool(table["agree"].iloc[0])
    assert math.isnan(table["predicted_accel_g"].iloc[1]) and "not measured" in table["note"].iloc[1]
    assert check.level_label("force", 0.3) == "F = 0.3 N"
