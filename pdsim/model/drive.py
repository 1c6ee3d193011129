"""The drive of a run: the base amplitude U of Eq. (4) (coupled) or the box's (kinematic), or the force on the
primary (``primary.excitation = "force"``), and the acceleration amplitude A_gamma it aims at, each from the
other through the rigidly loaded primary, or the rigidly loaded structure of several modes
(:mod:`pdsim.model.modes`)."""

from __future__ import annotations

from pdsim.model import primary

AXES = ("x", "y", "z")
"""The drive axes: the box and the structure move along one; gravity stays along -z."""


def axis_index(config) -> int:
    """0, 1 or 2: the drive axis of ``config`` as a coordinate index."""
    return AXES.index(config.drive_axis)


def axis_gravity_m_s2(config) -> float:
    """g along the drive axis: the primary's weight acts along it only when it is vertical."""
    return config.primary.gravity_m_s2 if config.drive_axis == "z" else 0.0


def force_driven(config) -> bool:
    return config.primary.excitation == "force"


def rest_position_m(config) -> float:
    """The primary's rest along the drive axis, -(M + m_p) g / K (Eq. 1 at rest); 0 sideways, where gravity
    does not act along it."""
    if config.drive_axis != "z":
        return 0.0
    return primary.static_position_m(config.primary, config.particles_mass_kg)


def rigid_response(config) -> complex:
    """The damper's point's complex motion per unit level (m per m of U, or m per N) with the spheres as a
    rigid load: Z/U = (K + i w C)/(K - (M + m) w^2 + i w C), Z/F = 1/(K - (M + m) w^2 + i w C), or of the
    modes (:func:`pdsim.model.modes.point_response`)."""
    p, w, load = config.primary, config.omega_rad_s, config.particles_mass_kg
    if p.modes:
        from pdsim.model import modes

        if force_driven(config):
            return modes.point_response(p.modes, w, load, force_N=1.0,
                                        force_shapes=[m.participation for m in p.modes])
        return modes.point_response(p.modes, w, load, base_amplitude_m=1.0)
    if force_driven(config):
        return 1.0 / complex(p.stiffness_N_m - (p.mass_kg + load) * w * w, w * p.damping_N_s_m)
    return primary.transfer(p, load, w)


def target_accel_g(config) -> float:
    """A_gamma/g aimed at: given, or that of the rigidly loaded primary (or modes) for U or F."""
    if config.accel_g is not None:
        return float(config.accel_g)
    g = config.primary.gravity_m_s2
    if config.drive == "kinematic":
        return config.amplitude_m * config.omega_rad_s**2 / g
    if force_driven(config):
        return config.primary.force_amplitude_N * config.omega_rad_s**2 * abs(rigid_response(config)) / g
    if config.primary.modes:
        return config.amplitude_m * config.omega_rad_s**2 * abs(rigid_response(config)) / g
    return primary.accel_for_base_amplitude(config.primary, config.particles_mass_kg, config.omega_rad_s,
                                            config.amplitude_m) / g


def amplitude_m(config) -> float:
    """U of Eq. (4) (coupled) or the box amplitude (kinematic); 0 for a force-driven primary (its base rests)."""
    if force_driven(config):
        return 0.0
    if config.amplitude_m is not None:
        return float(config.amplitude_m)
    accel = config.accel_g * config.primary.gravity_m_s2
    if config.drive == "kinematic":
        return accel / config.omega_rad_s**2
    if config.primary.modes:
        return accel / (config.omega_rad_s**2 * abs(rigid_response(config)))
    return primary.base_amplitude_for_accel(config.primary, config.particles_mass_kg, config.omega_rad_s, accel)


def force_amplitude_N(config) -> float:
    """F of a force-driven primary: given, or the force that moves the rigidly loaded primary (or modes) with
    accel_g: F = A_gamma / (w^2 |Z/F|) (0 for base excitation)."""
    if not force_driven(config):
        return 0.0
    if config.primary.force_amplitude_N is not None:
        return float(config.primary.force_amplitude_N)
    accel = config.accel_g * config.primary.gravity_m_s2
    return accel / (config.omega_rad_s**2 * abs(rigid_response(config)))


def level(config) -> float:
    """The drive's level: U (m) for base excitation, F (N) for a force."""
    return force_amplitude_N(config) if force_driven(config) else amplitude_m(config)

