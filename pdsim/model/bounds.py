"""Plausibility bounds: sizes and levels no particle damper has, refused with the physical reason before
anything is built.

A value beyond one of these is a slip (millimetres read as metres, a missing minus sign in an
exponent) far more often than a design, and it costs the machine: a lattice of 10^11 sites, a mesh
nobody can check, a box amplitude of a kilometre. Each bound is a stated multiple of the physics it
guards, far beyond every shipped campaign (their largest values are in docs/cli.md, "Bounds", whose
table a test reads against these constants). Memory is the other guard (:mod:`pdsim.model.budget`):
these hold on any machine.
"""

from __future__ import annotations

from pdsim.errors import ConfigError
from pdsim.model import lattice

MAX_PARTICLES = 10**7
"""Spheres in one run: the native engine takes about 33 ns a sphere a step (docs/benchmarks.md), so
10^7 spheres are a third of a second a step, days for one period at the paper's time step."""

MAX_REPLICAS = 100_000
"""Seeds of one ``pdsim run --seeds N``, as the runs of a campaign (:data:`pdsim.campaign.spec.MAX_RUNS`):
each is a run directory, and 10^5 runs of even the 15-sphere column are days; 10^9 seeds took 1.7 GB
just to list."""

MAX_CLASSES = 100
"""Classes of spheres (size classes times materials): each is one LIGGGHTS atom type and every pair of
them has its own contact coefficients; 100 classes are 5,050 pairs, and a size law is resolved to a
fraction of a percent of its moments by 10 to 20."""

MAX_TRIANGLES = 100_000
"""Triangles of a cavity's STL file: each costs about 8 kB to read, check and test the lattice against
(0.8 GB for 10^5; 1.3 million took 7.6 GB), and a surface that fine has features 100 times smaller than
a sphere of a cavity a few hundred spheres across, which no sphere can feel."""

MAX_ACROSS_DIAMETERS = 1000
"""Largest width of a cavity (a box's, a cylinder's, a mesh's bounding box), in largest sphere
diameters: a layer 1000 diameters across holds about 10^6 spheres, a tenth of :data:`MAX_PARTICLES`;
a cavity wider is nearly always a length in the wrong unit (a file in millimetres read as metres is
1000 times too wide). The shipped campaigns' widest is 16 diameters."""

MIN_ACROSS_DIAMETERS = 1.0
"""Smallest width of a mesh cavity, in largest sphere diameters: a cavity narrower than a sphere holds
none (a file in metres given a scale for millimetres is 1000 times too small)."""

MAX_LATTICE_SITES = 10**7
"""Sites of the initial lattice a mesh cavity's bounding box holds: each is tested against the surface
(about 20 us each, so 10^7 are minutes), and a cavity that holds that many is as big as the largest
bed (:data:`MAX_PARTICLES`)."""

MAX_STROKE_DEFLECTIONS = 1000
"""Largest displacement amplitude of the primary (coupled drive: A_gamma / omega^2 of the rigidly loaded
mass), in static deflections (M + m_p) g / K: the primary is a linear spring (Eq. 1), and no spring
stays linear over a stroke of a thousand times its sag under its load (1.1 m for the paper's). The
shipped campaigns' largest is 43 (8 Hz, 12 g)."""

MAX_RISE_WIDTHS = 10_000
"""Largest ballistic rise (A_gamma / omega)^2 / (2 g) of a sphere thrown at the floor's peak speed, in
the cavity's widest lateral size: the walls are made 16 such rises high (:data:`pdsim.model.geometry.
RISE_MARGIN`), and a bed thrown ten thousand widths high is no longer in a box at all (1e6 g at 160 Hz
throws it 4,800 km). The shipped campaigns' largest is 42 (8 Hz, 12 g, q1d)."""

MAX_CYLINDER_FACETS = 4096
"""Sides of a cylinder's polygon (``enclosure.cylinder_facets``): 4096 sides are within
R (1/cos(pi/4096) - 1) = 3e-7 R of the cylinder (4 nm for 12 mm), a thousandth of a contact's overlap;
more only add triangles, and their count grows as the square of the sides (each strip is cut into rows
as it narrows, :data:`pdsim.model.geometry.STRIP_MIN_ANGLE_DEG`): 10^5 sides took more than 2 GB."""

MIN_TRIANGLE_SHAPE = 1e-6
"""Smallest shape of a cavity's triangle: twice its area over its longest edge squared (its height over
that edge; sqrt(3)/2 for an equilateral triangle): a sliver below it has no direction of its own (its
normal is rounding error), so spheres touching it are pushed any way."""

MILLIMETRE = 0.001


def check_counts(config) -> None:
    """The number of spheres (:data:`MAX_PARTICLES`)."""
    n = config.n_particles
    if n > MAX_PARTICLES:
        raise ConfigError("particles", f"{n} spheres are more than the {MAX_PARTICLES:.0e} one run may have: at "
                          "about 33 ns a sphere a step, one period would take days; a damper's bed is "
                          "studied with a few thousand")


def check_classes(grains) -> None:
    """The classes of a size distribution and mixture (:data:`MAX_CLASSES`), counted from its fields
    before any class is built."""
    if grains.classes > MAX_CLASSES:
        raise ConfigError("classes", f"{grains.classes} size classes are more than {MAX_CLASSES}: each is a "
                          "LIGGGHTS atom type, every pair of them a set of contact coefficients; 10 to 20 "
                          "resolve a size law")
    sizes = len(grains.sizes) if grains.sizes is not None else grains.classes if grains.law is not None else 1
    materials = len(grains.mixture) if grains.mixture is not None else 1
    if sizes * materials > MAX_CLASSES:
        name = "mixture" if sizes <= MAX_CLASSES and materials > 1 else "sizes" if grains.sizes is not None \
            else "classes"
        raise ConfigError(name, f"{sizes} sizes of {materials} materials are {sizes * materials} classes of "
                          f"spheres, more than {MAX_CLASSES}: each is a LIGGGHTS atom type, every pair of them "
                          "a set of contact coefficients; fewer sizes or materials")


def check_facets(enclosure) -> None:
    """The sides of a cylinder's polygon (:data:`MAX_CYLINDER_FACETS`)."""
    if enclosure.cylinder_facets > MAX_CYLINDER_FACETS:
        raise ConfigError("cylinder_facets", f"{enclosure.cylinder_facets} sides are more than {MAX_CYLINDER_FACETS}, "
                          "whose polygon is within 3e-7 of the radius of the cylinder already; more only add "
                          "triangles, as the square of the sides")


def check_cavity(config) -> None:
    """The cavity's width, from one to :data:`MAX_ACROSS_DIAMETERS` largest diameters; a mesh cavity's
    refusal names ``enclosure.mesh_scale``, with the scale that would fit if the file looks like
    millimetres (or metres)."""
    d = 2.0 * config.max_radius_m
    shape = config.enclosure.shape
    if shape == "mesh":
        _check_mesh(config, d)
        return
    if shape == "cylinder":
        widths, name = (2.0 * config.enclosure.radius_m,), "enclosure.radius_m"
    else:
        widths, name = config.box_size_m, "box_m"
    widest = max(widths)
    if widest > MAX_ACROSS_DIAMETERS * d:
        raise ConfigError(name, f"the cavity is {widest:.4g} m across, {widest / d:.3g} sphere diameters "
                          f"(d = {d:.4g} m), more than the {MAX_ACROSS_DIAMETERS} a run can fill (a layer that "
                          "wide is a million spheres); is the length in metres?")


def _check_mesh(config, d: float) -> None:
    cavity = config.enclosure.cavity()
    scale = config.enclosure.mesh_scale
    extents = cavity.extents_m
    widest, narrowest = max(extents), min(extents)
    name = "enclosure.mesh_scale"
    if widest <= MAX_ACROSS_DIAMETERS * d and narrowest >= MIN_ACROSS_DIAMETERS * d:
        sites = lattice.sites_estimate(extents, d)
        if sites > MAX_LATTICE_SITES:
            raise ConfigError(name, f"the cavity of {cavity.source!r} ({_dims(extents)}) holds about {sites:.3g} "
                              f"sites of the initial lattice, more than the {MAX_LATTICE_SITES:.0e} that can be "
                              "tested against its surface (minutes each million); a smaller cavity or larger "
                              "spheres")
        return
    fits = [s for s in (MILLIMETRE, 1.0) if s != scale and _fits([e / scale * s for e in extents], d)]
    hint = (f"the file's lengths look like {'millimetres' if fits[0] == MILLIMETRE else 'metres'}: give "
            f"enclosure.mesh_scale = {fits[0]:g}" if fits else
            "enclosure.mesh_scale is metres per length unit of the file (0.001 for millimetres)")
    if widest > MAX_ACROSS_DIAMETERS * d:
        raise ConfigError(name, f"{scale:g} m per unit makes the cavity of {cavity.source!r} {_dims(extents)}, "
                          f"{widest / d:.3g} sphere diameters across (d = {d:.4g} m), more than the "
                          f"{MAX_ACROSS_DIAMETERS} a run can fill; {hint}")
    raise ConfigError(name, f"{scale:g} m per unit makes the cavity of {cavity.source!r} {_dims(extents)}, "
                      f"narrower than one sphere (d = {d:.4g} m), so it holds none; {hint}")


def _fits(extents, d: float) -> bool:
    return max(extents) <= MAX_ACROSS_DIAMETERS * d and min(extents) >= MIN_ACROSS_DIAMETERS * d


def _dims(extents) -> str:
    return " x ".join(f"{e:.4g}" for e in extents) + " m"


def check_drive(config) -> None:
    """The drive's level against the cavity's width (:data:`MAX_RISE_WIDTHS`) and, coupled, against the
    primary's static deflection (:data:`MAX_STROKE_DEFLECTIONS`); refusals name the field given
    (``accel_g`` or ``amplitude_m``)."""
    from pdsim.model import drive

    name = "accel_g" if config.accel_g is not None else (
        "primary.force_amplitude_N" if drive.force_driven(config) else "amplitude_m")
    g = config.primary.gravity_m_s2
    accel = drive.target_accel_g(config) * g
    w = config.omega_rad_s
    speed = accel / w
    rise = speed * speed / (2.0 * g)
    width = max(config.box_size_m)
    if config.accel_g is not None:
        given = f"A_gamma = {accel / g:.4g} g"
    elif drive.force_driven(config):
        given = f"primary.force_amplitude_N = {config.primary.force_amplitude_N:.4g} N (A_gamma = {accel / g:.4g} g)"
    else:
        given = f"amplitude_m = {config.amplitude_m:.4g} m (A_gamma = {accel / g:.4g} g)"
    if not rise <= MAX_RISE_WIDTHS * width:
        raise ConfigError(name, f"{given} at {config.frequency_hz:g} Hz throws a sphere "
                          f"{rise:.3g} m high (the floor's peak speed {speed:.3g} m/s), more than "
                          f"{MAX_RISE_WIDTHS} times the cavity's width ({width:.3g} m): the walls would be "
                          "16 such rises high and the bed no longer in a box; a damper is driven at a few g")
    if config.drive != "coupled" or config.primary.modes:
        return  # the modes' static deflection is not known from their table
    stroke = accel / (w * w)
    p = config.primary
    static = (p.mass_kg + config.particles_mass_kg) * g / p.stiffness_N_m
    if not stroke <= MAX_STROKE_DEFLECTIONS * static:
        raise ConfigError(name, f"{given} at {config.frequency_hz:g} Hz moves the primary "
                          f"{stroke:.3g} m either way, more than {MAX_STROKE_DEFLECTIONS} times its static "
                          f"deflection (M + m_p) g / K = {static:.3g} m: no spring stays linear (Eq. 1) over "
                          "such a stroke; a damper is driven at a few g")
