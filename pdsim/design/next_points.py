"""Where an adaptive fit's next runs go (:mod:`pdsim.design.adaptive`): the fixed points of the harmonic
balance near the resonance peak, scored by how far one posterior standard deviation of either surface there
moves the peak; a batch of the best, each discounting those it is correlated with; and how low the rest
of a budget can take the peak's error.

A point is a drive and a frequency: a target A_gamma/g (``accel_g``), or the user's base amplitude
(``amplitude_m``) where the structure is the runs' own primary, so that the run lands on the response
itself (``expected_accel_g``: the fixed point it was chosen for).
"""

from __future__ import annotations

import math

import numpy as np

DIGITS = 4
"""Significant digits a chosen point's A_gamma/g and f are rounded to: its runs' keys are readable, and a
resumed fit that chose again would give the same keys."""
SAME_POINT = 0.02
"""Scaled distance (the region is [0, 1]^2 in (ln A_gamma, ln f)) under which a chosen point is one already
run: it gets more seeds."""
WINDOW_FRACTION = 0.5
"""Frequencies whose response (any branch) reaches this fraction of the peak are where the peak can move to:
the candidates, and the frequencies the peak is searched over when a surface is bent."""
FLOOR_POINTS = 4
"""Distinct best points the rest of the budget is imagined spent at, for :func:`floor`."""


def rounded(x: float) -> float:
    """``x`` to :data:`DIGITS` significant digits."""
    return float(f"{x:.{DIGITS}g}")


def _correlation(surface, quantity: str, at: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The fitted kernel's correlation between the surface's inputs ``at`` (one point) and ``x`` (many)."""
    theta = np.asarray(surface.kernels[quantity], dtype=float)
    length = np.exp(theta[1:3])
    return np.exp(-0.5 * np.sum(((x - at) / length) ** 2, axis=1))


def _window(surface, structure, target, frequencies):
    """The frequencies the peak can move to (any branch reaching :data:`WINDOW_FRACTION` of the peak, and
    their neighbours), their A_gamma/g grids, the surfaces' means on them, and the fixed points there
    (the candidates, as (A_gamma/g, f))."""
    from pdsim.design import response

    grids = {f: response.searched(surface, f) for f in frequencies}
    means = {f: response.means(surface, a, f) for f, a in grids.items()}
    roots = {f: response.fixed_points(surface, structure, f, a, *means[f], target.level, target.excitation)
             for f, a in grids.items()}
    g = structure.gravity_m_s2
    reach = {f: max((r for r, _ in roots[f]), default=0.0) * g / (2 * math.pi * f) ** 2 for f in frequencies}
    top = max(reach.values())
    keep = [k for k, f in enumerate(frequencies) if reach[f] >= WINDOW_FRACTION * top]
    near = sorted({j for k in keep for j in range(max(0, k - 2), min(len(frequencies), k + 3))})
    window = [frequencies[k] for k in near]
    candidates = [(root, f) for f in window for root, _ in roots[f]]
    return {f: grids[f] for f in window}, {f: means[f] for f in window}, candidates


def _peak_z(surface, structure, target, grids: dict, values: dict) -> float:
    """The highest stable fixed point's Z over the window; a frequency without one adds nothing."""
    from pdsim.design import response

    best = 0.0
    for f, a in grids.items():
        roots = [r for r, stable in response.fixed_points(surface, structure, f, a, *values[f], target.level,
                                                          target.excitation) if stable]
        if roots:
            best = max(best, max(roots) * structure.gravity_m_s2 / (2 * math.pi * f) ** 2)
    return best


def scores(surface, structure, target, points: int | None = None):
    """The candidates (the fixed points of the mean surfaces at the window's frequencies) and, for each, how
    much one posterior standard deviation of either surface there moves the peak (m): each surface bent
    by its standard deviation at the candidate times the fitted kernel's correlation with it, up and
    down, half the difference of the two peaks; the two quantities added in quadrature."""
    from pdsim.design import response, surrogate

    frequencies = list(np.linspace(*target.band_hz, points or response.PEAK_POINTS))
    grids, values, candidates = _window(surface, structure, target, frequencies)
    if not candidates:
        return np.zeros((0, 2)), np.zeros(0)
    cand = np.array(candidates)
    inputs = {f: surface._inputs(a, np.full(len(a), f)) for f, a in grids.items()}
    sds = {q: surface.predict(q, cand[:, 0], cand[:, 1], check=False)[1] for q in surrogate.QUANTITIES}
    out = np.zeros(len(cand))
    for i, (a_c, f_c) in enumerate(cand):
        at = surface._inputs([a_c], [f_c])[0]
        moved = []
        for k, quantity in enumerate(surrogate.QUANTITIES):
            sd = float(sds[quantity][i])
            tops = []
            for sign in (1.0, -1.0):
                bent = {}
                for f, x in inputs.items():
                    pair = list(values[f])
                    pair[k] = pair[k] + sign * sd * _correlation(surface, quantity, at, x)
                    bent[f] = tuple(pair)
                tops.append(_peak_z(surface, structure, target, grids, bent))
            moved.append(0.5 * (tops[0] - tops[1]))
        out[i] = math.hypot(*moved)
    return cand, out


def key_of(entry: dict) -> tuple:
    """What makes a point one point: its drive (a target A_gamma/g, or a base amplitude) and its frequency."""
    if "amplitude_m" in entry:
        return ("amplitude_m", entry["amplitude_m"], entry["frequency_hz"])
    return ("accel_g", entry["accel_g"], entry["frequency_hz"])


def expected_accel_g(entry: dict) -> float:
    """The A_gamma/g a point is run at: its target, or for a run at the base amplitude the fixed point it was
    chosen for (the run itself lands on the response's own)."""
    return entry["accel_g"] if "accel_g" in entry else entry["expected_accel_g"]


def seeds_at(entries: list[dict]) -> dict:
    """Each point's (:func:`key_of`) last seed run."""
    last: dict = {}
    for e in entries:
        last[key_of(e)] = max(last.get(key_of(e), 0), max(e["seeds"]))
    return last


def choose(surface, structure, target, region, entries: list[dict], n: int,
           direct: float | None = None) -> list[dict]:
    """The next ``n`` points: the best-scoring candidates, each discounting the others by its correlation with
    them; a point chosen at one already run (within :data:`SAME_POINT`) is that point with more seeds.

    ``direct``: the base amplitude (m) the runs are driven at instead of a target A_gamma, where the
    structure is the campaign's own primary: a run at the user's level and frequency lands on the
    response's fixed point itself, where a target A_gamma set through the empty primary lands off it by
    what the bed detunes (at the paper's 3d damper's top, 1.45 g for 2.0 g)."""
    cand, score = scores(surface, structure, target)
    chosen: list[dict] = []
    if not len(cand):
        return chosen
    score = score.copy()
    x = surface._inputs(cand[:, 0], cand[:, 1])
    last_seed = seeds_at(entries)
    per = len(region.seeds)
    for _ in range(min(n, len(cand))):
        k = int(np.argmax(score))
        if not score[k] > 0:
            break
        a = float(np.clip(rounded(cand[k, 0]), *region.accel_g))
        f = float(np.clip(rounded(cand[k, 1]), *region.frequency_hz))
        point = {"accel_g": a} if direct is None else {"amplitude_m": direct, "expected_accel_g": a}
        point["frequency_hz"] = f
        # the same point is one of the same drive near enough: in (A_gamma, f), or at the amplitude in f
        same = [key for key in last_seed if key[0] == key_of(point)[0] and (direct is None or key[1] == direct)]
        if same:
            here = region.scaled(a, f)[0]
            there = region.scaled([a if direct is not None else key[1] for key in same], [key[2] for key in same])
            if direct is not None:
                there[:, 0] = here[0]
            dist = np.hypot(*(there - here).T)
            j = int(np.argmin(dist))
            if dist[j] < SAME_POINT:
                point["frequency_hz"] = same[j][2]
                if direct is None:
                    point["accel_g"] = same[j][1]
        key = key_of(point)
        start = last_seed[key] + 1 if key in last_seed else region.seeds[0]
        point["seeds"] = list(range(start, start + per))
        last_seed[key] = point["seeds"][-1]
        point["score_m"] = float(score[k])
        chosen.append(point)
        corr = np.maximum(*(_correlation(surface, q, x[k], x) for q in ("m_over_mp", "eta_over_mass_ratio")))
        score *= 1.0 - corr**2
    return chosen


def floor(surface, structure, target, region, entries: list[dict], runs_left: int) -> float:
    """The peak's relative error if the ``runs_left`` were spent at the best points now (up to
    :data:`FLOOR_POINTS` of them, the runs shared among them), each giving the surfaces' mean with the
    seeds' median error shrunk by its share of seeds: how low the budget can take the error, so that a
    target below it is said at once. An estimate: the hyperparameters are kept, as is the mean."""
    from pdsim.design import response
    from pdsim.design.surrogate import Surface

    per = len(region.seeds)
    points = runs_left // per
    if points < 1:
        return math.nan
    best = choose(surface, structure, target, region, entries, min(FLOOR_POINTS, points))
    if not best:
        return math.nan
    share = points / len(best)
    a = np.array([expected_accel_g(b) for b in best])
    f = np.array([b["frequency_hz"] for b in best])
    values = {}
    for q, (mean, err) in surface.values.items():
        guess = surface.predict(q, a, f, std=False, check=False)
        values[q] = (np.concatenate([mean, guess]),
                     np.concatenate([err, np.full(len(a), np.median(err) / math.sqrt(share))]))
    imagined = Surface(np.concatenate([surface.accel_g, a]), np.concatenate([surface.frequency_hz, f]), values,
                       surface.kernels, surface.damper, surface.transforms)
    top = response.peak(imagined, structure, target.band_hz, target.level, target.excitation)
    return top.z_err_m / top.z_m


