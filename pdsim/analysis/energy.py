"""The energy audit of one run: over the analysed whole periods, the box's work on the spheres
against the energy their contacts dissipate and the change of their kinetic and potential energy.

    W_box = D + dKE + dPE (+ the contacts' elastic energy, which changes by far less)

``W_box`` = -sum F_p v_box dt and ``D`` = -sum over contacts of F_d . v_rel dt, F_d the contact force's
dissipative part (Eq. 6's damping, Eq. 7's friction) and v_rel at the step's full velocity, are summed at
every step by the native kernels (:func:`pdsim.engines.native.kernels._dissipation`); the spheres' energies are read at the start and the end of
the analysed periods. The residual (W_box - D - dKE - dPE) / W_box is zero but for the integration's
error: one that grows beyond :data:`RESIDUAL_MAX` says the time step is too coarse for the stiffest
contact, and the run is invalid. LIGGGHTS 3.8.0 reports no contact's dissipation:
its deck sums the box's work at every step and prints the spheres' energies, so its runs carry ``energy_in_J``
and eta from the energy the balance says they dissipated (W - dKE - dPE), with no residual.

eta from the dissipated energy, on Eq. (8)'s definition (docs/model.md, "The energy audit"): with the
fundamentals, F = -(M + m) e^{-i theta} Gamma, tan(theta) = eta, and over a cycle the spring delivers
(pi / omega^2) (M + m) A_gamma^2 sin(theta), all of which the bed dissipates in the steady state (M is
rigid). So sin(theta) = D_cycle omega^2 / (pi (M + m) A_gamma^2), A_gamma the physical amplitude.
"""

from __future__ import annotations

import math

RESIDUAL_MAX = 0.02
"""Largest relative energy residual of a valid run. Each force's work is counted as velocity Verlet does it,
F . v_{n+1} dt over its two half kicks, so what is left open is the error of the contacts' elastic energy
integrated with a finite step, second order in it. The paper's 3d box at 160 Hz, 4 g: 0.40, 0.085, 0.020 and
0.00 % at 1/10, 1/20 (dt auto), 1/40 and 1/80 of the Hertz contact time; a q1d bed under a lid 0.2 d above
it, 0.9 % at 1/10, 0.18 % at dt auto; a ball damped 100 times Table 1's, 0.46 % at 1/10. 2 % is twice the
largest residual seen at the coarsest time step pdsim accepts (1/10): beyond it the contacts are not
resolved, whatever the estimate of the impact speed said."""


def audit(meta: dict, periods: int, omega_rad_s: float, total_mass_kg: float, accel_m_s2: float,
          bed_mass_kg: float) -> dict:
    """The result's energy fields from an engine's ``audit_start`` and ``audit_end`` (kinetic, potential,
    dissipated, work; J): empty where the engine has no audit.

    The residual is relative to the larger of the work, the dissipation and the bed's kinetic energy at the
    box's velocity amplitude, once a period (periods m_p (A_gamma/omega)^2 / 2): a bed that hardly
    dissipates (a column clamped by its lid) is then not judged on the noise of next to nothing."""
    start, end = meta.get("audit_start"), meta.get("audit_end")
    if start is None or end is None or periods < 1:
        return {}
    kinetic, potential, dissipated, work = (float(b) - float(a) for a, b in zip(start, end))
    out = {"energy_in_J": work, "energy_dissipated_J": dissipated}
    scale = max(abs(work), abs(dissipated), periods * 0.5 * bed_mass_kg * (accel_m_s2 / omega_rad_s) ** 2)
    out["energy_residual"] = (work - dissipated - kinetic - potential) / scale if scale > 0 else math.nan
    # an engine that reports no dissipation (LIGGGHTS): what the balance says the bed dissipated
    taken = dissipated if math.isfinite(dissipated) else work - kinetic - potential
    per_cycle = taken / periods
    sine = per_cycle * omega_rad_s**2 / (math.pi * total_mass_kg * accel_m_s2**2) if accel_m_s2 > 0 else math.nan
    out["eta_from_energy"] = math.tan(math.asin(sine)) if abs(sine) < 1 else math.nan
    return out


def verdict(fields: dict, accel_g: float) -> str:
    """Why a run whose audit is ``fields`` is invalid: empty if the energy closes (or there is no audit, or
    the bed moves with the box, A_gamma < g, where both sides are next to nothing)."""
    residual = fields.get("energy_residual", math.nan)
    if not math.isfinite(residual) or accel_g < 1.0 or abs(residual) <= RESIDUAL_MAX:
        return ""
    return (f"the energy does not close: the box's work on the spheres and what they dissipated and gained "
            f"differ by {100 * residual:+.1f} % (at most {100 * RESIDUAL_MAX:g} %): the time step is too coarse "
            "for the stiffest contact; give a smaller dt (for example dt = \"contact/40\")")
