"""The drive of a run: the base amplitude U of Eq. (4) (coupled) or the box's (kinematic), and the
acceleration amplitude A_gamma it aims at, each from the other through the rigidly loaded primary."""

from __future__ import annotations

from pdsim.model import primary


def target_accel_g(config) -> float:
    """A_gamma/g aimed at: given, or that of the rigidly loaded primary system for U."""
    if config.accel_g is not None:
        return float(config.accel_g)
    g = config.primary.gravity_m_s2
    if config.drive == "kinematic":
        return config.amplitude_m * config.omega_rad_s**2 / g
    return primary.accel_for_base_amplitude(config.primary, config.particles_mass_kg, config.omega_rad_s,
                                            config.amplitude_m) / g


def amplitude_m(config) -> float:
    """U of Eq. (4) (coupled) or the box amplitude (kinematic)."""
    if config.amplitude_m is not None:
        return float(config.amplitude_m)
    accel = config.accel_g * config.primary.gravity_m_s2
    if config.drive == "kinematic":
        return accel / config.omega_rad_s**2
    return primary.base_amplitude_for_accel(config.primary, config.particles_mass_kg, config.omega_rad_s, accel)
