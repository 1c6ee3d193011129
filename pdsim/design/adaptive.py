"""Surfaces that sample themselves to a target: ``pdsim design fit CAMPAIGN --adaptive --target-peak-error E``.

A grid of accelerations x frequencies spends most of its runs where the structure's response does not go.
What a designer asks of the surfaces is one number, the resonance peak of the response at their base
amplitude (or force) in their band (:func:`pdsim.design.response.peak`), with its error; so the runs are
chosen for that number:

1. An initial design: the four corners of the region (accelerations of the campaign's sweep x the band,
   so that the surfaces' hull covers the band) and space-filling points inside it (a scrambled Halton
   sequence in (ln A_gamma, ln f)), each run with the campaign's seeds.
2. Rounds: the surfaces are fitted (each point's noise its own seeds' error, :mod:`pdsim.design.surrogate`)
   and the peak found with its error over joint draws of both surfaces (the surfaces' posterior and the
   seeds' errors together). The next points are the fixed points of the harmonic balance near the peak
   whose uncertainty moves the peak most (:mod:`pdsim.design.next_points`), run at the user's base
   amplitude where the structure is the runs' own primary (so that each lands on the response itself).
   A point whose seeds the pooling rule gives no number is run again with more seeds, the corners first.
3. It stops when the peak's relative error is at most the target, or when another round would pass the
   run budget; at the first round with a peak it says so at once if the budget cannot reach the target
   (:func:`~pdsim.design.next_points.floor`: the error the rest of the budget would leave if spent at the
   best points).

The runs are campaign runs with their keys, in the work directory's ``runs/``; the rounds are journalled
in its ``adaptive.json`` before their runs start, so a killed fit run again runs only what is missing and
chooses the same points. The surface file records the runs used, every round's points and the peak's error
after it, and why it stopped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pdsim.analysis.pooling import MIN_SEEDS
from pdsim.design.next_points import choose, floor, key_of, rounded, seeds_at
from pdsim.errors import ConfigError

FORMAT = "pdsim-adaptive-1"
JOURNAL = "adaptive.json"
INITIAL_POINTS = 8
"""Points of the initial design: the region's four corners and four inside."""
BATCH_POINTS = 2
"""Points a round adds: with two seeds each, four runs, which fill two workers twice."""
BUDGET_RUNS = 64
@dataclass(frozen=True)
class Target:
    """What an adaptive fit aims at: the peak of the response at ``level`` (a base amplitude, m, or a force,
    N: ``excitation``) in ``band_hz``, to a relative error ``peak_error``, within ``budget_runs`` runs."""

    peak_error: float
    band_hz: tuple
    level: float
    excitation: str = "base"
    budget_runs: int = BUDGET_RUNS
    initial_points: int = INITIAL_POINTS
    batch_points: int = BATCH_POINTS


@dataclass(frozen=True)
class Region:
    """The campaign's damper over A_gamma/g in ``accel_g`` x f in ``frequency_hz`` (the band), each point run
    with ``seeds`` (the campaign's first seeds)."""

    accel_g: tuple
    frequency_hz: tuple
    seeds: tuple

    def scaled(self, accel_g, frequency_hz) -> np.ndarray:
        """(ln A_gamma, ln f) scaled to [0, 1] over the region."""
        lo = np.log([self.accel_g[0], self.frequency_hz[0]])
        hi = np.log([self.accel_g[1], self.frequency_hz[1]])
        x = np.column_stack([np.log(np.atleast_1d(accel_g)), np.log(np.atleast_1d(frequency_hz))])
        return (x - lo) / (hi - lo)

    def unscaled(self, x) -> tuple:
        lo = np.log([self.accel_g[0], self.frequency_hz[0]])
        hi = np.log([self.accel_g[1], self.frequency_hz[1]])
        a, f = np.exp(lo + np.asarray(x) * (hi - lo)).T
        return a, f


def _option(name: str, reason: str) -> ConfigError:
    return ConfigError(name, reason)


def check_target(target: Target, seeds: int) -> None:
    """The target's own values, before anything else is read: a ConfigError naming the option."""
    e = target.peak_error
    if not (isinstance(e, (int, float)) and math.isfinite(e) and 0 < e < 1):
        raise _option("--target-peak-error", f"must be a relative error between 0 and 1 (0.01 is 1 %), got {e!r}")
    if not (math.isfinite(target.level) and target.level > 0):
        raise _option("--base-amplitude" if target.excitation == "base" else "--force",
                      f"must be a positive finite number, got {target.level!r}")
    lo, hi = target.band_hz
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise _option("--from/--to", f"need 0 < from < to, got {lo!r} and {hi!r}")
    if not 4 < target.initial_points <= 1000:
        raise _option("--initial", f"must be 5 to 1000 points (the region's four corners and at least one "
                      f"inside), got {target.initial_points}")
    if not 1 <= target.batch_points <= 100:
        raise _option("--batch", f"must be 1 to 100 points a round, got {target.batch_points}")
    first = target.initial_points * seeds
    if target.budget_runs < first:
        raise _option("--budget", f"{target.budget_runs} runs do not pay for the initial design: "
                      f"{target.initial_points} points x {seeds} seeds = {first} runs")
    if target.budget_runs > 100_000:
        raise _option("--budget", f"must be at most 100000 runs, got {target.budget_runs}")


def region_of(campaign, target: Target) -> Region:
    """The region an adaptive fit samples: the campaign's swept accelerations (their lowest to highest) over
    the band, with its seeds; a ConfigError naming what is wrong, before any run."""
    axes = {axis.name: axis.values for axis in campaign.spec.axes}
    if campaign.spec.ensemble is not None:
        raise _option("campaign", "has seeds = \"auto\"; an adaptive fit needs a fixed number of seeds a point "
                      "(seeds = 2 or more)")
    other = [name for name in axes if name not in ("accel_g", "frequency_hz", "seed")]
    if other:
        raise _option("campaign", f"sweeps {other[0]}; an adaptive fit samples one damper over accel_g and "
                      "frequency_hz (sweep those, with seeds)")
    if "accel_g" not in axes or len(set(axes["accel_g"])) < 2:
        raise _option("campaign", "does not sweep accel_g over two values or more: its lowest and highest are "
                      "the accelerations the adaptive fit samples between")
    if "frequency_hz" not in axes or len(set(axes["frequency_hz"])) < 2:
        raise _option("campaign", "does not sweep frequency_hz: its range is where the band must lie")
    seeds = tuple(axes.get("seed", ()))
    if len(seeds) < 2:
        raise _option("campaign", "has fewer than two seeds a point (sweep.seeds): a point's noise is its seeds' "
                      "spread")
    config = campaign.points[0].config
    if config.accel_g is None:
        raise _option("campaign", "drives its runs at a fixed amplitude; an adaptive fit sets accel_g")
    f_lo, f_hi = min(axes["frequency_hz"]), max(axes["frequency_hz"])
    lo, hi = target.band_hz
    if lo < f_lo or hi > f_hi:
        raise _option("--from/--to", f"{lo:g}-{hi:g} Hz lies outside the campaign's frequencies "
                      f"({f_lo:.4g}-{f_hi:.4g} Hz, sweep.frequency_hz): the region it samples is within them")
    check_target(target, len(seeds))
    return Region((float(min(axes["accel_g"])), float(max(axes["accel_g"]))), (float(lo), float(hi)), seeds)


def initial_design(region: Region, n: int) -> list[tuple]:
    """The region's four corners and ``n`` - 4 points of a scrambled Halton sequence inside it (seeded:
    the same every time), as (A_gamma/g, f) rounded."""
    from scipy.stats import qmc

    corners = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=float)
    inside = qmc.Halton(d=2, scramble=True, seed=0).random(n - 4)
    a, f = region.unscaled(np.vstack([corners, 0.05 + 0.9 * inside]))
    return [(rounded(x), rounded(y)) for x, y in zip(a, f)]


# -- the journal -----------------------------------------------------------------------------------------


def fingerprint(campaign, region: Region, target: Target) -> str:
    """What the chosen points depend on (not the target's error nor the budget, which a resumed fit may
    change)."""
    base = campaign.points[0].config.to_dict()
    for name in ("accel_g", "frequency_hz", "seed"):
        base.pop(name, None)
    what = [base, dataclasses.astuple(region), list(target.band_hz), target.level, target.excitation,
            target.initial_points, target.batch_points]
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:16]


def read_journal(path: Path, expected: str) -> dict | None:
    """The journal in the work directory, if there is one and it is this fit's; a ConfigError naming the work
    directory if it is another's or damaged."""
    from pdsim import files
    from pdsim.errors import DamagedFile

    if not path.exists():
        return None
    try:
        data = files.read_json(path, DamagedFile)
    except DamagedFile as err:
        raise _option("--workdir", f"{path} is damaged ({err.reason}); move it away to start the fit again") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("rounds"), list):
        raise _option("--workdir", f"{path} is not an adaptive fit's journal; give another --workdir")
    if data.get("fingerprint") != expected:
        raise _option("--workdir", f"{path} is the journal of another fit (another campaign, region, band, level, "
                      "initial design or batch); give another --workdir, or move it away to start again")
    return data


def _write(path: Path, journal: dict) -> None:
    from pdsim.rundir.layout import atomic_write_text

    atomic_write_text(path, json.dumps(journal, indent=1) + "\n")


def _entries(journal: dict) -> list[dict]:
    return [p for r in journal["rounds"] for p in r["points"]]


def within_budget(journal: dict, budget_runs: int) -> list[dict]:
    """The journalled rounds past ``budget_runs`` runs, taken out of ``journal`` (with its stop): a fit
    resumed with a lower budget than it ran with stops where that budget would have (round 0, the
    initial design, is within any budget :func:`check_target` accepts)."""
    total, keep = 0, 0
    for keep, entry in enumerate(journal["rounds"]):
        total += sum(len(p["seeds"]) for p in entry["points"])
        if total > budget_runs and keep > 0:
            break
    else:
        return []
    dropped = journal["rounds"][keep:]
    journal["rounds"] = journal["rounds"][:keep]
    journal.pop("stop", None)
    return dropped


# -- the runs ---------------------------------------------------------------------------------------------


def campaign_of(campaign, workdir: Path, entries: list[dict]):
    """The runs of ``entries`` (each {accel_g or amplitude_m, frequency_hz, seeds}) as a campaign of the
    original's base, its runs in ``workdir``/runs: the same keys as any campaign's run of the same
    configuration."""
    from pdsim.campaign import spec
    from pdsim.campaign.api import Campaign

    drives = sorted({key_of(e)[0] for e in entries})
    axes = tuple(spec.Axis(name, tuple(sorted({e[name] for e in entries if name in e})))
                 for name in (*drives, "frequency_hz")) + (
        spec.Axis("seed", tuple(sorted({s for e in entries for s in e["seeds"]}))),)
    parsed = dataclasses.replace(campaign.spec, output_dir=Path(workdir), axes=axes)
    points, seen = [], set()
    for e in entries:
        drive, value, f = key_of(e)
        for seed in e["seeds"]:
            params = {drive: value, "frequency_hz": f, "seed": seed}
            if drive == "amplitude_m":
                params = {"accel_g": None, **params}
            if (drive, value, f, seed) in seen:
                continue
            seen.add((drive, value, f, seed))
            what = f"A_gamma/g = {value:g}" if drive == "accel_g" else f"U = {value:g} m"
            where = f"adaptive point {what}, f = {f:g} Hz, seed {seed}"
            points.append(spec.Point(index=len(points), config=spec.build(parsed, params, where), params=params))
    return Campaign(parsed, points)


def surface_of(campaign, pooled, made: dict):
    """The surfaces of the fit's finished runs (``pooled``: their table's pooled rows): a point whose seeds a
    run found invalid keeps its valid seeds' number (nothing is pending once a round's runs are done)."""
    from pdsim.design import surrogate

    try:
        return surrogate.fit(pooled, surrogate.damper_of(campaign), made, whole=False)
    except ConfigError as err:
        if err.parameter != "table":
            raise
        raise ConfigError("campaign", f"after {made['runs']} runs {err.reason.removeprefix('has ')}: a point's "
                          f"seeds pool only if {MIN_SEEDS} of them were measured steady, or if their runs "
                          "converged (n_eff >= 20; docs/statistics.md); give the campaign more seeds "
                          f"(sweep.seeds = {MIN_SEEDS}) or longer runs (base.periods)") from None


# -- the fit ------------------------------------------------------------------------------------------------


def structure_of(surface, target: Target, modes=None):
    """What the response is balanced on: the surfaces' primary, or a structure of ``modes``."""
    from pdsim.design import response

    return response.structure_of(response.primary_of(surface.damper["primary"]), target.excitation, modes or ())


def _row_key(row) -> tuple:
    """:func:`key_of` of a pooled row of the fit's table."""
    a = getattr(row, "accel_g", None)
    if a is not None and a == a:
        return ("accel_g", a, row.frequency_hz)
    return ("amplitude_m", row.amplitude_m, row.frequency_hz)


def _unpooled(pooled, journal: dict, per: int) -> list[dict]:
    """The points whose seeds gave no pooled number (``pooled``: the fit's pooled rows), the initial design's
    corners first (the surfaces' hull needs them to cover the band), each as the same point with the next
    ``per`` seeds."""
    from pdsim.design.surrogate import usable

    have = {_row_key(r) for r in usable(pooled, whole=False).itertuples()}
    last_seed = seeds_at(_entries(journal))
    first = {}
    for e in _entries(journal):
        first.setdefault(key_of(e), e)
    corners = [key_of(c) for c in journal["rounds"][0]["points"][:4]]
    order = corners + [key for key in last_seed if key not in corners]
    out = []
    for key in order:
        if key in have:
            continue
        point = {k: v for k, v in first[key].items() if k not in ("seeds", "score_m")}
        point["seeds"] = list(range(last_seed[key] + 1, last_seed[key] + 1 + per))
        out.append(point)
    return out


def _round_record(journal: dict, k: int, runs: int, top, error: float) -> None:
    journal["rounds"][k].update(runs=runs, peak_hz=top.frequency_hz, peak_z_m=top.z_m, peak_z_err_m=top.z_err_m,
                                peak_error=error)


def run(campaign, target: Target, workdir: Path, workers: int | None = None, say=print, modes=None):
    """Sample the campaign's damper to the target, resuming the journal in ``workdir``; returns (the surface,
    its record: target, rounds, stop). The caller holds ``workdir`` (one fit writes it at a time)."""
    from pdsim.design import response

    region = region_of(campaign, target)
    workdir = Path(workdir)
    path = workdir / JOURNAL
    if not workdir.exists() or not any(workdir.iterdir()):
        from pdsim.rundir.layout import mark

        mark(workdir)  # pdsim's, so that the runner writes the runs into it
    print_ = fingerprint(campaign, region, target)
    journal = read_journal(path, print_)
    if journal is None:
        first = [{"accel_g": a, "frequency_hz": f, "seeds": list(region.seeds)}
                 for a, f in initial_design(region, target.initial_points)]
        journal = {"format": FORMAT, "fingerprint": print_, "campaign": str(campaign.spec.path),
                   "region": {"accel_g": list(region.accel_g), "frequency_hz": list(region.frequency_hz),
                              "seeds": list(region.seeds)},
                   "rounds": [{"round": 0, "points": first}]}
        _write(path, journal)
        say(f"initial design: {len(first)} points x {len(region.seeds)} seeds in A_gamma/g "
            f"{region.accel_g[0]:g}-{region.accel_g[1]:g}, f {region.frequency_hz[0]:g}-{region.frequency_hz[1]:g} Hz")
    else:
        say(f"resuming the adaptive fit in {workdir} ({len(journal['rounds'])} rounds journalled)")
        dropped = within_budget(journal, target.budget_runs)
        if dropped:
            _write(path, journal)
            say(f"  rounds {dropped[0]['round']}-{dropped[-1]['round']} of the journal pass the budget of "
                f"{target.budget_runs} runs: left out (their finished runs stay in {workdir / 'runs'})")
    if len(region.seeds) < MIN_SEEDS:
        say(f"note: with {len(region.seeds)} seeds a point has a number only if its runs converge (n_eff >= 20 of "
            f"{campaign.points[0].config.periods} periods); {MIN_SEEDS} seeds measured steady always pool")
    config = campaign.points[0].config
    # runs at the user's level land on the response itself, when the structure is the runs' own primary
    direct = (target.level if target.excitation == "base" and not modes and config.drive == "coupled"
              and not config.primary.modes else None)
    stop = None
    while True:
        k = len(journal["rounds"]) - 1
        entries = _entries(journal)
        runs_campaign = campaign_of(campaign, workdir, entries)
        planned = len(runs_campaign.points)
        say(f"round {k}: {len(journal['rounds'][k]['points'])} points, {planned} runs in all")
        runs_campaign.run(workers=workers)
        from pdsim.design.surrogate import runs_used

        runs, pooled = runs_campaign.tables()  # one survey of the run directories a round
        used = runs_used(runs)
        try:
            surface = surface_of(campaign, pooled, {"runs": used})
            structure = structure_of(surface, target, modes)
            top = response.peak(surface, structure, target.band_hz, target.level, target.excitation)
        except ConfigError as err:
            # too few points with a number, or a corner without one (the band then lies outside the
            # surfaces' hull): they are run again with more seeds, corners first, while the budget allows
            per = len(region.seeds)
            again = _unpooled(pooled, journal, per)[:max(0, (target.budget_runs - used) // per)]
            if not again:
                if err.parameter == "band":
                    raise ConfigError("campaign", f"after {used} runs the response {err.reason}; widen the "
                                      "campaign's sweep.accel_g") from None
                raise
            say(f"  {len(again)} points have no number yet (their seeds were not all steady, docs/statistics.md): "
                "run again with more seeds")
            journal["rounds"][k]["runs"] = used
            journal["rounds"].append({"round": k + 1, "points": again, "repair": True})
            _write(path, journal)
            continue
        error = top.z_err_m / top.z_m if math.isfinite(top.z_err_m) else math.nan
        _round_record(journal, k, used, top, error)
        say(f"  after {used} runs: peak {top.z_m * 1e3:.5g} ± {top.z_err_m * 1e3:.2g} mm at {top.frequency_hz:.4g} Hz, "
            f"relative error {error:.3g} (target {target.peak_error:.3g})")
        if not math.isfinite(error):
            stop = {"reason": "unchecked", "note": "the peak's error could not be estimated from the draws (too "
                    "few of them found a stable peak); more points are needed than the budget checks"}
        elif error <= target.peak_error:
            stop = {"reason": "target", "note": f"the peak's relative error {error:.3g} is at most the target "
                    f"{target.peak_error:.3g}"}
        elif used + target.batch_points * len(region.seeds) > target.budget_runs:
            stop = {"reason": "budget", "note": f"another round would pass the budget of {target.budget_runs} runs; "
                    f"the peak's relative error is {error:.3g}, the target {target.peak_error:.3g}"}
        elif not any("floor" in r for r in journal["rounds"]):
            # at the first round with a peak (after the initial design, or after its points were run again)
            low = floor(surface, structure, target, region, entries, target.budget_runs - used)
            journal["rounds"][k]["floor"] = low
            if math.isfinite(low) and low > target.peak_error:
                stop = {"reason": "unreachable", "note": f"the budget of {target.budget_runs} runs can take the "
                        f"peak's relative error to about {low:.3g} at best, above the target {target.peak_error:.3g}: "
                        "raise --budget or --target-peak-error"}
        if stop is None:
            nxt = choose(surface, structure, target, region, entries, target.batch_points, direct)
            if not nxt:
                stop = {"reason": "no candidate", "note": "no point moves the peak any more"}
        if stop is not None:
            journal["stop"] = stop
            _write(path, journal)
            say(f"stopped ({stop['reason']}): {stop['note']}")
            record = {"target": {"peak_error": target.peak_error, "band_hz": list(target.band_hz),
                                 "level": target.level, "excitation": target.excitation,
                                 "budget_runs": target.budget_runs},
                      "region": journal["region"], "rounds": journal["rounds"], "stop": stop}
            made = {"runs": used, "adaptive": record}
            surface = dataclasses.replace(surface, made=made)
            return surface, record
        journal["rounds"].append({"round": k + 1, "points": nxt})
        _write(path, journal)
