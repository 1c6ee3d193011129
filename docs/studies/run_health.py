"""Run health on the shipped dampers (docs/validation.md, "Run health"): how long each bed takes to settle
by the measure of pdsim.model.settling, its state then, and whether the paper's fixed 0.1 s would have
settled it, in both engines; and the envelope and steady-state checks of a short drive after it.

    .venv/bin/python docs/studies/run_health.py     # about 5 minutes on 2 cores; writes run_health.json

Each damper is the [base] of a shipped campaign (or the paper's box), driven for 30 periods after 20.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).with_suffix(".json")

DAMPERS = {
    "paper 1d": dict(confinement="1d", frequency_hz=160.0, accel_g=4.0),
    "paper q1d": dict(confinement="q1d", frequency_hz=160.0, accel_g=4.0),
    "paper q2d": dict(confinement="q2d", frequency_hz=160.0, accel_g=4.0),
    "paper 3d": dict(confinement="3d", frequency_hz=160.0, accel_g=4.0),
    "q2d uniform 2-3 mm": dict(confinement="q2d", frequency_hz=160.0, accel_g=4.0,
                                           grains={"law": "uniform", "min_radius_m": 0.002, "max_radius_m": 0.003}),
    "lognormal 3d bed": "crossval_polydisperse_40hz.toml",
    "mixture": "crossval_mixture_40hz.toml",
    "STL hexagonal pocket": "crossval_cavity_hex_40hz.toml",
}


def config_of(spec, settle_s, engine):
    from pdsim import RunConfig

    if isinstance(spec, str):
        base = RunConfig.from_toml(ROOT / "campaigns" / spec)
        return base.replace(settle_s=settle_s, engine=engine, periods=30, transient=20, settle_check=False)
    return RunConfig(**spec, settle_s=settle_s, engine=engine, periods=30, transient=20, settle_check=False)


def main() -> int:
    from pdsim.run import simulate

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in DAMPERS.items():
            for engine in ("native", "liggghts"):
                for settle in ("auto", 0.1):
                    start = time.monotonic()
                    config = config_of(spec, settle, engine)
                    r = simulate(config, Path(tmp) / f"{len(rows)}")
                    from pdsim.model import settling

                    rows.append(dict(damper=name, engine=engine, settle_s=settle, settle_time_s=r.settle_time_s,
                                     ke_over_pe=r.settle_ke_over_pe, carried=r.settle_weight_carried,
                                     settled=bool(r.settle_ke_over_pe <= settling.KE_PE_MAX
                                                  and r.settle_weight_carried >= settling.CARRIED_MIN),
                                     m_over_mp=r.m_over_mp, m_over_mp_err=r.m_over_mp_err,
                                     envelope_drift_g=r.envelope_drift_g, envelope_drift_err_g=r.envelope_drift_err_g,
                                     equilibration_period=r.equilibration_period, converged=r.converged,
                                     valid=r.valid, invalid_reason=r.invalid_reason,
                                     eta_over_mass_ratio=r.eta_over_mass_ratio,
                                     eta_over_mass_ratio_err=r.eta_over_mass_ratio_err,
                                     eta_from_energy_over_mass_ratio=r.eta_from_energy / (r.mp_kg / config.primary.mass_kg),
                                     energy_residual=r.energy_residual,
                                     wall_s=round(time.monotonic() - start, 1)))
                    print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    OUT.write_text(json.dumps({"date": time.strftime("%Y-%m-%d"), "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
