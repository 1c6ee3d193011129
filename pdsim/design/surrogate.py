"""Surfaces of m and eta over the motion: m/m_p(A_gamma, f) and eta/(m_p/M)(A_gamma, f) of one damper,
interpolated from a campaign's seeds by Gaussian-process regression, with their uncertainty.

Gaussian-process regression is the field's standard for a smooth response sampled at a few costly,
noisy points: it interpolates, it takes each point's own error (the pooled seeds' standard error, as
the noise of that point), and it says how uncertain it is between the points. scikit-learn's
``GaussianProcessRegressor`` is the well-kept implementation; its kernel here is a constant times an
anisotropic squared exponential in (ln A_gamma/g, ln f) (accelerations and frequencies span decades),
the inputs scaled to [0, 1], the outputs normalised.

A surface is saved as JSON beside the campaign's table: the training points, their errors and the
fitted kernel's hyperparameters, so that reloading it refits nothing and predicts the same numbers.
It refuses a point outside the sampled region: the convex hull of the points in (ln A_gamma/g, ln f).

A loss factor is never negative (a damper that created energy), so eta is fitted through the inverse of
the softplus, y = ln(exp(eta/s) - 1), and predicted as s ln(1 + exp(y)) (format 2, :data:`TRANSFORMS`; s is
:data:`SOFTPLUS_SCALE` of the largest eta): its surface, its draws and every response predicted from them keep
eta > 0. Well above s the warp is linear, so where the damper works the surface is the linear fit it was;
between a rigid bed's eta ~ 1e-4 and s it is logarithmic, so it cannot dip below zero there (the linear fit
of the paper's 3d damper reached -0.089 at 11 Hz). m/m_p stays linear (it may be negative: the paper's negative mass). A surface of format 1 (fitted
linearly before 2026-12-24) still loads, its eta clipped at zero.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pdsim import files
from pdsim.errors import ConfigError, SurfaceFileError, shorten

QUANTITIES = {"m_over_mp": "m/m_p", "eta_over_mass_ratio": "eta/(m_p/M)"}
"""The two surfaces: the table columns they are fitted to, and how they are named."""
FORMAT = "pdsim-surface-2"
FORMATS = ("pdsim-surface-1", FORMAT)
"""What :func:`load` reads: format 1 had no transforms."""
SOFTPLUS_SCALE = 0.01
"""s of the warp, as a fraction of the quantity's largest sampled value: below it logarithmic, above linear.
At 0.01 the shipped checks agree point for point as with the linear fit (14 of 16, 9 of 10); at 0.05 the
glass damper's steep flank moved out of agreement at one point (docs/design.md)."""
TRANSFORMS = {"eta_over_mass_ratio": f"softplus/{SOFTPLUS_SCALE:g}"}
"""The quantities fitted through the inverse softplus (format 2): positive by construction. The warp's s is
written with it, so a saved surface predicts with the warp it was fitted in."""
LOG_FLOOR = 1e-3
"""Values below this fraction of the largest are fitted at it (a measured eta of zero or below, within its
error, is a rigid bed's: the warp's logarithm would be -inf)."""
MIN_WARPED_ERROR = 0.01
"""The least error a warped point is given, in the warp's units (keeps the fit well conditioned)."""
MIN_POINTS = 6
HULL_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Surface:
    """One damper's two surfaces over (A_gamma/g, f), and what they were fitted to."""

    accel_g: np.ndarray = field(repr=False)
    """The sampled points' measured A_gamma/g (n)."""
    frequency_hz: np.ndarray = field(repr=False)
    values: dict = field(repr=False)
    """quantity -> (mean (n), standard error (n)) at the points."""
    kernels: dict = field(repr=False)
    """quantity -> the fitted kernel's log-hyperparameters (scikit-learn's ``theta``)."""
    damper: dict
    """What the surfaces are of: the campaign, its primary (M, K, C), m_p and the damper's fields."""
    transforms: dict = field(default_factory=dict)
    """quantity -> ``"log"`` for those fitted on a log scale (:data:`TRANSFORMS`); empty for format 1."""
    made: dict = field(default_factory=dict)
    """How it was made, as its file records it: ``runs``, the runs its points pooled (finished or failed);
    for a surface that sampled itself (:mod:`pdsim.design.adaptive`), ``adaptive``: its target, rounds and
    why it stopped. Empty for a surface saved before it was recorded."""

    @property
    def mass_ratio(self) -> float:
        return self.damper["mp_kg"] / self.damper["primary"]["mass_kg"]

    def _inputs(self, accel_g, frequency_hz) -> np.ndarray:
        """(ln A_gamma/g, ln f) scaled to [0, 1] by the sampled ranges."""
        a, f = np.log(np.asarray(accel_g, dtype=float)), np.log(np.asarray(frequency_hz, dtype=float))
        lo = np.array([math.log(self.accel_g.min()), math.log(self.frequency_hz.min())])
        hi = np.array([math.log(self.accel_g.max()), math.log(self.frequency_hz.max())])
        return (np.column_stack([a.ravel(), f.ravel()]) - lo) / np.where(hi > lo, hi - lo, 1.0)

    def inside(self, accel_g, frequency_hz) -> np.ndarray:
        """Whether each (A_gamma/g, f) lies in the sampled region (the points' convex hull)."""
        cache = self.__dict__.setdefault("_models", {})
        if "hull" not in cache:  # built once: a prediction asks at every frequency
            from scipy.spatial import Delaunay

            cache["hull"] = Delaunay(self._inputs(self.accel_g, self.frequency_hz))
        return cache["hull"].find_simplex(self._inputs(accel_g, frequency_hz), tol=HULL_TOLERANCE) >= 0

    def predict(self, quantity: str, accel_g, frequency_hz, std: bool = True, check: bool = True):
        """The surface ``quantity`` (a key of :data:`QUANTITIES`) at the points, and its standard
        deviation; a ConfigError if a point is outside the sampled region (``check``)."""
        a, f = np.broadcast_arrays(np.asarray(accel_g, dtype=float), np.asarray(frequency_hz, dtype=float))
        if check and not self.inside(a, f).all():
            bad = np.flatnonzero(~self.inside(a, f))[0]
            raise ConfigError("surface", f"A_gamma/g = {a.ravel()[bad]:.4g} at f = {f.ravel()[bad]:.4g} Hz is outside "
                              f"the sampled region (A_gamma/g {self.accel_g.min():.3g}-{self.accel_g.max():.3g}, "
                              f"f {self.frequency_hz.min():.4g}-{self.frequency_hz.max():.4g} Hz, their hull): a "
                              "surface does not extrapolate")
        gp = self._model(quantity)
        with one_blas_thread():
            mean, sd = gp.predict(self._inputs(a, f), return_std=True)
        if _is_warp(self.transforms.get(quantity)):
            # the posterior's median through the warp, and its standard deviation to first order
            scale = self._scale(quantity)
            sd = scale * _sigmoid(mean) * sd
            mean = scale * np.logaddexp(0.0, mean)
        elif quantity in TRANSFORMS:
            mean = np.maximum(mean, 0.0)  # a format-1 surface: eta clipped at zero
        return (mean.reshape(a.shape), sd.reshape(a.shape)) if std else mean.reshape(a.shape)

    def sample(self, quantity: str, accel_g, frequency_hz, n: int, seed: int = 0) -> np.ndarray:
        """``n`` draws (n, points) of the surface's posterior at the points, jointly (for bands)."""
        gp = self._model(quantity)
        x = self._inputs(accel_g, frequency_hz)
        with one_blas_thread():
            draws = gp.sample_y(x, n_samples=n, random_state=seed).T
        if _is_warp(self.transforms.get(quantity)):
            return self._scale(quantity) * np.logaddexp(0.0, draws)
        return np.maximum(draws, 0.0) if quantity in TRANSFORMS else draws

    def _scale(self, quantity: str) -> float:
        return warp_scale(self.values[quantity], self.transforms[quantity])

    def _model(self, quantity: str):
        cache = self.__dict__.setdefault("_models", {})
        if quantity not in cache:
            mean, err = _fitted_values(self.values[quantity], self.transforms.get(quantity))
            cache[quantity] = _regressor(self._inputs(self.accel_g, self.frequency_hz), mean, err,
                                         np.asarray(self.kernels[quantity]))
        return cache[quantity]

    def save(self, path: Path, overwrite: bool = True) -> Path:
        """Write the surface to ``path``; without ``overwrite``, only if no file is there (a second writer
        is refused, naming the file)."""
        data = {
            "format": FORMAT if self.transforms else FORMATS[0],
            "damper": self.damper,
            "accel_g": self.accel_g.tolist(),
            "frequency_hz": self.frequency_hz.tolist(),
            "values": {q: [m.tolist(), e.tolist()] for q, (m, e) in self.values.items()},
            "kernels": {q: list(map(float, k)) for q, k in self.kernels.items()},
            "transforms": dict(self.transforms),
            **self.made,
        }
        from pdsim.rundir.layout import atomic_write_text, publish_new

        text = json.dumps(data, indent=1) + "\n"
        if overwrite:
            atomic_write_text(Path(path), text)
        else:
            publish_new(Path(path), text.encode(), "--out")
        return Path(path)


_CONTROLLER = []


def one_blas_thread():
    """BLAS and LAPACK on one thread while a surface is fitted, predicted or drawn from. A draw factors the
    posterior's covariance of a few hundred points (an SVD, in scikit-learn's ``sample_y``): on one thread
    0.015 s; on OpenBLAS's two threads of a 2-core machine that is busy with other work, 0.1 to 1.2 s (its
    threads wait for each other), 40 s of a 35-frequency prediction. One thread also makes a draw the same
    on a machine of any number of cores: with two, the covariance differed from one thread's in its last
    bits (7e-17), the draws by 6e-8, and the band's ends at the glass damper's peak by 1 %, the fixed
    points' sensitivity near a jump."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController  # scikit-learn's own dependency

        # made once scikit-learn (and its BLAS) is loaded: a controller knows the libraries loaded when made
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def _is_warp(transform) -> bool:
    return isinstance(transform, str) and transform.startswith("softplus/")


def _top(values) -> float:
    """The largest of a quantity's sampled values and errors (a surface of eta = 0 everywhere, a rigid damper,
    still has its errors), or a tiny positive number."""
    mean, err = (np.asarray(v, dtype=float) for v in values)
    return max(float(np.max(mean)), float(np.max(err)), 1e-12)


def warp_scale(values, transform: str) -> float:
    """s of the softplus warp ``transform`` (``softplus/FRACTION``) of a quantity sampled at ``values``
    ((mean, error)): that fraction of the largest value (or error)."""
    return float(transform.partition("/")[2]) * _top(values)


def _sigmoid(y):
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(y, dtype=float)))


def _fitted_values(values, transform: str | None):
    """(mean, error) as the regressor fits them: as measured, or warped (:data:`TRANSFORMS`), y = ln(exp(v/s)
    - 1) with its error through dy/dv = 1 / (s (1 - exp(-v/s)))."""
    mean, err = (np.asarray(v, dtype=float) for v in values)
    if not _is_warp(transform):
        return mean, err
    scale = warp_scale(values, transform)
    x = np.maximum(mean, LOG_FLOOR * _top(values)) / scale
    warped = x + np.log(-np.expm1(-x))  # ln(exp(x) - 1), without overflow
    slope = 1.0 / (scale * -np.expm1(-x))
    return warped, np.maximum(np.maximum(err, 0.0) * slope, MIN_WARPED_ERROR)


def _kernel():
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    return ConstantKernel(1.0, (1e-3, 1e3)) * RBF(length_scale=[0.3, 0.3], length_scale_bounds=(0.03, 100.0))


def _regressor(x: np.ndarray, mean: np.ndarray, err: np.ndarray, theta: np.ndarray | None):
    """A fitted regressor: hyperparameters optimised (``theta`` None) or given (as saved)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    scale = float(np.std(mean)) or 1.0
    # each point's noise is its own error, in the normalised units scikit-learn fits in
    alpha = np.maximum((np.asarray(err) / scale) ** 2, 1e-10)
    kernel = _kernel()
    if theta is not None:
        kernel = kernel.clone_with_theta(theta)
    gp = GaussianProcessRegressor(kernel=kernel, alpha=alpha, normalize_y=True,
                                  optimizer=None if theta is not None else "fmin_l_bfgs_b",
                                  n_restarts_optimizer=0 if theta is not None else 4, random_state=0)
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings(), one_blas_thread():
        # a surface flat along an axis takes the longest length scale allowed: that is its answer
        warnings.simplefilter("ignore", ConvergenceWarning)
        return gp.fit(x, mean)


NEEDED = ("measured_accel_g", "frequency_hz", *QUANTITIES, *(q + "_err" for q in QUANTITIES))
"""What a point of a campaign's table needs to be one of a surface's points."""


def usable(frame, whole: bool = True):
    """The rows of a collected campaign table (its ``pooled`` rows, or its runs if it has none) a surface is
    fitted to: with every column of :data:`NEEDED`, and complete (every seed valid), or with ``whole``
    False, pooled from the seeds that are (a caller whose runs have all finished: a point some of whose
    seeds a run found invalid still has the valid seeds' number)."""
    rows = frame[frame["row"] == "pooled"] if "row" in frame.columns and (frame["row"] == "pooled").any() else frame
    if "status" in rows.columns and whole:
        rows = rows[rows["status"] == "complete"]
    missing = [c for c in NEEDED if c not in rows.columns]
    if missing:
        raise ConfigError("table", f"has no column {missing[0]!r}: not a collected pdsim campaign table")
    return rows.dropna(subset=list(NEEDED))


def fit(table, damper: dict, made: dict | None = None, whole: bool = True) -> Surface:
    """The surfaces of a collected campaign table (its ``pooled`` rows, or its runs if it has none):
    each point's measured A_gamma/g, f, and both quantities with their errors."""
    import pandas as pd

    rows = usable(table if isinstance(table, pd.DataFrame) else pd.read_csv(table), whole)
    if len(rows) < MIN_POINTS:
        raise ConfigError("table", f"has {len(rows)} finished points; a surface needs at least {MIN_POINTS}")
    if rows["frequency_hz"].nunique() < 2 or rows["measured_accel_g"].nunique() < 2:
        raise ConfigError("table", "samples one frequency or one acceleration only: a surface needs both varied")
    a = rows["measured_accel_g"].to_numpy(float)
    f = rows["frequency_hz"].to_numpy(float)
    values = {q: (rows[q].to_numpy(float), rows[q + "_err"].to_numpy(float)) for q in QUANTITIES}
    return refit(Surface(a, f, values, {}, damper, made=dict(made or {})))


def refit(surface: Surface) -> Surface:
    """``surface``'s points fitted anew, by this code's rule (:data:`TRANSFORMS`): how a shipped surface of
    an older format is brought up to date without its runs (its points, errors and damper are kept)."""
    x = surface._inputs(surface.accel_g, surface.frequency_hz)
    kernels = {q: _regressor(x, *_fitted_values(v, TRANSFORMS.get(q)), None).kernel_.theta.tolist()
               for q, v in surface.values.items()}
    return Surface(surface.accel_g, surface.frequency_hz, surface.values, kernels, surface.damper, dict(TRANSFORMS),
                   dict(surface.made))


def damper_of(campaign) -> dict:
    """What a campaign's surfaces are of: the campaign, its primary, m_p and the damper's fields."""
    base = campaign.points[0].config
    return {"campaign": str(campaign.spec.path), "mp_kg": base.particles_mass_kg,
            "primary": base.primary.model_dump(), "config": base.to_dict()}


def runs_used(runs) -> int:
    """The runs a campaign's table (one row a run) spent: finished or failed, not those still to run."""
    return int(runs["status"].isin(("complete", "failed")).sum()) if "status" in runs.columns else len(runs)


def of_campaign(campaign, made: dict | None = None, whole: bool = True) -> Surface:
    """The surfaces of a campaign's (:class:`pdsim.campaign.api.Campaign`) finished runs, pooled over
    their seeds, with what they are of (:func:`damper_of`) and how they were made (``runs`` and ``made``);
    ``whole``: as :func:`usable`."""
    runs, pooled = campaign.tables()
    return fit(pooled, damper_of(campaign), {"runs": runs_used(runs), **(made or {})}, whole)


MAX_POINTS = 2000
"""The most points a saved surface may have: far above a campaign's, below where a fit takes the memory."""
LARGEST_VALUE = 1e6
"""The largest |m/m_p|, |eta/(m_p/M)|, error, A_gamma/g or f (Hz) a saved surface may hold: far above any
damper's, far below where the fit's arithmetic overflows."""
KERNEL_SLACK = 1e-6
"""How far (in ln) a saved hyperparameter may sit outside the kernel's bounds: the fit ends on them."""


def _numbers(value, where: str, n: int | None = None, low: float = -LARGEST_VALUE,
             positive: bool = False) -> np.ndarray:
    """``value``, a list of finite numbers (``n`` of them) in [low, LARGEST_VALUE] (above zero if ``positive``),
    as an array; a ConfigError naming ``where`` otherwise."""
    if not isinstance(value, list):
        raise ConfigError(where, f"must be a list of numbers, got {type(value).__name__}")
    if n is not None and len(value) != n:
        raise ConfigError(where, f"has {len(value)} values, not {n}")
    for k, x in enumerate(value):
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ConfigError(f"{where}[{k}]", f"must be a number, got {type(x).__name__}")
    try:
        out = np.array(value, dtype=float)
    except OverflowError:  # an integer beyond any float
        raise ConfigError(where, f"holds a number beyond {LARGEST_VALUE:g}") from None
    bad = ~np.isfinite(out) | (out < low) | (out > LARGEST_VALUE) | ((out <= 0) if positive else False)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        need = "above zero" if positive else f"at least {low:g}"
        raise ConfigError(f"{where}[{k}]", f"must be a finite number {need} and at most {LARGEST_VALUE:g}, "
                          f"got {value[k]!r}")
    return out


def _table(data, where: str) -> dict:
    """``data[where]``: a table of both quantities (:data:`QUANTITIES`)."""
    value = data.get(where)
    if not isinstance(value, dict):
        raise ConfigError(where, f"must be a table of {', '.join(QUANTITIES)}, got {type(value).__name__}")
    missing = [q for q in QUANTITIES if q not in value]
    if missing:
        raise ConfigError(where, f"has no {missing[0]}")
    unknown = [q for q in value if q not in QUANTITIES]
    if unknown:
        raise ConfigError(where, f"has an unknown quantity {unknown[0]!r}; a surface has {', '.join(QUANTITIES)}")
    return value


def _theta(value, where: str) -> list:
    """A kernel's log-hyperparameters, checked against the kernel's own bounds."""
    bounds = _kernel().bounds
    theta = _numbers(value, where, n=len(bounds), low=-LARGEST_VALUE)
    outside = (theta < bounds[:, 0] - KERNEL_SLACK) | (theta > bounds[:, 1] + KERNEL_SLACK)
    if outside.any():
        k = int(np.flatnonzero(outside)[0])
        raise ConfigError(f"{where}[{k}]", f"{theta[k]:.6g} is outside the kernel's bounds "
                          f"{bounds[k, 0]:.6g}-{bounds[k, 1]:.6g} (in ln): not a fitted hyperparameter")
    return theta.tolist()


def _transforms(data) -> dict:
    """A file's transforms, checked: each a warp this code knows, of a known quantity, with a sane scale."""
    if not isinstance(data, dict):
        raise ConfigError("transforms", f"must be a table, got {type(data).__name__}")
    for q, t in data.items():
        if q not in QUANTITIES:
            raise ConfigError("transforms", f"has an unknown quantity {q!r}")
        if not _is_warp(t):
            raise ConfigError(f"transforms.{q}", f"unknown transform {shorten(repr(t))}; this pdsim knows softplus/S")
        try:
            scale = float(t.partition("/")[2])
        except ValueError:
            raise ConfigError(f"transforms.{q}", f"the warp's scale of {shorten(repr(t))} is not a number") from None
        if not 1e-6 <= scale <= 10.0:
            raise ConfigError(f"transforms.{q}", f"the warp's scale must be between 1e-6 and 10, got {shorten(t)}")
    return dict(data)


def _damper(value) -> dict:
    """The damper's fields the commands use: m_p and the primary the surfaces were measured on."""
    from pdsim.design.response import number, primary_of

    if not isinstance(value, dict):
        raise ConfigError("damper", f"must be a table (mp_kg, primary, ...), got {type(value).__name__}")
    if "mp_kg" not in value:
        raise ConfigError("damper.mp_kg", "is missing")
    number(value["mp_kg"], "damper.mp_kg")
    if "primary" not in value:
        raise ConfigError("damper.primary", "is missing")
    try:
        primary_of(value["primary"])
    except ConfigError as err:
        raise ConfigError(f"damper.{err.parameter}", err.reason) from None
    return dict(value)


def _made(data: dict) -> dict:
    """How a file's surface was made (``runs``, ``adaptive``), checked as far as the commands read it."""
    made = {}
    if "runs" in data:
        runs = data["runs"]
        if isinstance(runs, bool) or not isinstance(runs, int) or not 0 <= runs <= 10**9:
            raise ConfigError("runs", f"must be a whole number of runs, at least 0, got {shorten(repr(runs))}")
        made["runs"] = runs
    if "adaptive" in data:
        if not isinstance(data["adaptive"], dict):
            raise ConfigError("adaptive", f"must be a table (target, rounds, stop), got "
                              f"{type(data['adaptive']).__name__}")
        made["adaptive"] = data["adaptive"]
    return made


def _surface(data) -> Surface:
    """The surface a file's value holds, every field the commands use checked; a ConfigError naming the
    field otherwise."""
    if not isinstance(data, dict):
        raise ConfigError("its value", f"is a JSON {type(data).__name__}, not a pdsim surface (a table, "
                          f"format {FORMAT})")
    if data.get("format") not in FORMATS:
        raise ConfigError("format", f"is {shorten(repr(data.get('format')))}; this pdsim reads {' and '.join(FORMATS)}")
    accel = _numbers(data.get("accel_g"), "accel_g", positive=True)
    n = len(accel)
    if not MIN_POINTS <= n <= MAX_POINTS:
        raise ConfigError("accel_g", f"has {n} points; a surface has {MIN_POINTS} to {MAX_POINTS}")
    frequency = _numbers(data.get("frequency_hz"), "frequency_hz", n=n, positive=True)
    values = {}
    for q, pair in _table(data, "values").items():
        if not isinstance(pair, list) or len(pair) != 2:
            raise ConfigError(f"values.{q}", "must be [means, errors], two lists of numbers")
        values[q] = (_numbers(pair[0], f"values.{q}[0]", n=n), _numbers(pair[1], f"values.{q}[1]", n=n, low=0.0))
    kernels = {q: _theta(k, f"kernels.{q}") for q, k in _table(data, "kernels").items()}
    surface = Surface(accel, frequency, values, kernels, _damper(data.get("damper")),
                      _transforms(data.get("transforms", {})), _made(data))
    if len(np.unique(accel)) < 2 or len(np.unique(frequency)) < 2:
        raise ConfigError("accel_g", "samples one frequency or one acceleration only: not a surface")
    from numpy.linalg import LinAlgError
    from scipy.spatial import QhullError

    try:
        # what predict and check build: made here, so that a surface that loads is one they can use
        surface.inside(accel[:1], frequency[:1])
        for q in QUANTITIES:
            surface._model(q)
    except QhullError:
        raise ConfigError("accel_g", "the points lie on a line in (ln A_gamma/g, ln f): they span no region") from None
    except (LinAlgError, ValueError) as err:
        raise ConfigError("kernels", f"the surface cannot be fitted with them ({shorten(str(err))})") from None
    return surface


def load(path: Path) -> Surface:
    """A saved surface, every field the commands use checked; a :class:`SurfaceFileError` naming the file
    and what is wrong if it is not one."""
    data = files.read_json(Path(path), SurfaceFileError)
    try:
        return _surface(data)
    except ConfigError as err:
        raise SurfaceFileError(path, f"{err.parameter}: {err.reason}") from None
