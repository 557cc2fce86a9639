"""The adaptive campaign's learner: a Gaussian-process model of the quantity over the domain,
the acquisition that picks the next runs for the goal, and a classifier of the runs that trip.

scikit-learn's `GaussianProcessRegressor` and `GaussianProcessClassifier` do the work
(docs/campaigns.md says why them and not BoTorch/Ax): inputs are scaled to the unit cube, the
kernel is an anisotropic Matérn-5/2 with a white-noise term, and its hyper-parameters are fitted
by marginal likelihood with seeded restarts, so the same runs give the same choices.

Acquisitions, by goal:
- map: integrated variance reduction (the posterior variance a run at x removes, summed over
  the domain), the rule for learning a whole surface to an accuracy;
- contour: the straddle, 1.96 σ(x) − |μ(x) − level| (Bryan et al. 2005), high where the sign of
  μ − level is least settled;
- maximum: expected improvement over the best mean seen.
A batch of N is chosen by the kriging believer: each pick is added at its posterior mean and the
model (hyper-parameters kept) is conditioned on it before the next pick.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr
from scipy.stats import qmc

from vivrig.campaign.adaptive_spec import AdaptiveSpec, Parameter

CANDIDATES = 1024  # Sobol points scored per pick
IVR_POINTS = 256  # where the variance a run removes is summed


@dataclass(frozen=True)
class Domain:
    """The parameters' box, and the map between it and the unit cube the GP sees (log ranges
    in log; a list of values at their place in [min, max], picks snapped to the nearest)."""

    names: tuple[str, ...]
    params: tuple[Parameter, ...]

    @classmethod
    def of(cls, spec: AdaptiveSpec) -> Domain:
        return cls(tuple(spec.parameters), tuple(spec.parameters.values()))

    @property
    def d(self) -> int:
        return len(self.names)

    def _lo_hi(self, p: Parameter) -> tuple[float, float]:
        lo, hi = p.bounds
        return (math.log(lo), math.log(hi)) if p.log else (lo, hi)

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, float))
        out = np.empty_like(X)
        for j, p in enumerate(self.params):
            lo, hi = self._lo_hi(p)
            x = np.log(X[:, j]) if p.log else X[:, j]
            out[:, j] = (x - lo) / (hi - lo)
        return out

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        U = np.atleast_2d(np.asarray(U, float))
        out = np.empty_like(U)
        for j, p in enumerate(self.params):
            lo, hi = self._lo_hi(p)
            x = lo + np.clip(U[:, j], 0.0, 1.0) * (hi - lo)
            x = np.exp(x) if p.log else x
            if p.values is not None:  # the allowed value nearest
                vals = np.asarray(p.values, float)
                x = vals[np.argmin(np.abs(x[:, None] - vals[None, :]), axis=1)]
            out[:, j] = x
        return out

    def snap(self, U: np.ndarray) -> np.ndarray:
        """Unit points moved onto the allowed values (and rounded to 6 significant figures
        in SI, so a run's label and hash do not carry the optimiser's last bits)."""
        X = self.from_unit(U)
        X = np.vectorize(lambda v: float(f"{v:.6g}"))(X)
        return self.to_unit(X)

    def sobol(self, n: int, seed: int) -> np.ndarray:
        """n scrambled Sobol points in the unit cube (snapped), the same for the same seed."""
        m = max(1, math.ceil(math.log2(max(n, 2))))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # n not a power of two: balance is not needed here
            pts = qmc.Sobol(self.d, scramble=True, seed=seed).random_base2(m)[:n]
        return self.snap(pts)

    def grid(self, per_axis: int) -> tuple[list[np.ndarray], np.ndarray]:
        """Each parameter's axis (SI) and the unit points of their product, row-major."""
        n = per_axis if self.d <= 2 else max(3, int(200_000 ** (1 / self.d)))
        axes = []
        for p in self.params:
            if p.values is not None:
                axes.append(np.asarray(sorted(p.values), float))
            else:
                lo, hi = p.bounds
                axes.append(np.geomspace(lo, hi, n) if p.log else np.linspace(lo, hi, n))
        mesh = np.meshgrid(*axes, indexing="ij")
        X = np.stack([m.ravel() for m in mesh], axis=1)
        return axes, self.to_unit(X)


def fit_regressor(U: np.ndarray, y: np.ndarray, seed: int, kernel=None):
    """The GP of the quantity: anisotropic Matérn-5/2 plus white noise, fitted by marginal
    likelihood (three seeded restarts); with `kernel` given, only conditioned on the data."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    d = U.shape[1]
    if kernel is None:
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(
            length_scale=np.full(d, 0.3), length_scale_bounds=(0.03, 20.0), nu=2.5
        ) + WhiteKernel(1e-3, (1e-8, 0.5))
        gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=3, random_state=seed)
    else:
        gp = GaussianProcessRegressor(kernel, normalize_y=True, optimizer=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # a bound reached is a fact, not a fault
        gp.fit(U, y)
    return gp


def noise_variance(gp) -> float:
    """The fitted white-noise variance in the quantity's units²."""
    k = gp.kernel_
    level = getattr(getattr(k, "k2", None), "noise_level", 0.0)
    return float(level) * float(np.squeeze(gp._y_train_std)) ** 2


def fit_classifier(U: np.ndarray, failed: np.ndarray, seed: int):
    """A GP classifier of P(the run trips or gives no result) over the domain; None until both
    outcomes have been seen."""
    if failed.size == 0 or failed.all() or not failed.any():
        return None
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessClassifier
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    d = U.shape[1]
    kernel = ConstantKernel(1.0, (1e-2, 1e2)) * RBF(np.full(d, 0.3), (0.05, 20.0))
    clf = GaussianProcessClassifier(kernel, random_state=seed, n_restarts_optimizer=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        clf.fit(U, failed.astype(int))
    return clf


def p_fail(clf, U: np.ndarray, failed: np.ndarray) -> np.ndarray:
    """P(trip) at U: the classifier's, or 1 everywhere when every run so far tripped, 0 when none."""
    if clf is not None:
        return clf.predict_proba(U)[:, 1]
    return np.full(len(U), 1.0 if failed.size and failed.all() else 0.0)


def scores(gp, goal: str, level: float, cands: np.ndarray, ivr_at: np.ndarray, best: float) -> np.ndarray:
    """The acquisition at each candidate, for the goal (larger is better)."""
    if goal == "map":
        Z = np.vstack([ivr_at, cands])
        _, cov = gp.predict(Z, return_cov=True)
        m = len(ivr_at)
        cross = cov[:m, m:]
        var_c = np.clip(np.diag(cov)[m:], 1e-18, None)
        return (cross**2).sum(axis=0) / (var_c + noise_variance(gp)) / m
    mu, sd = gp.predict(cands, return_std=True)
    if goal == "contour":
        return 1.96 * sd - np.abs(mu - level)
    z = (mu - best) / np.clip(sd, 1e-12, None)  # maximum: expected improvement
    return (mu - best) * ndtr(z) + sd * np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)


@dataclass(frozen=True)
class Proposal:
    """The unit points to run next, and the picks refused for their trip probability."""

    points: np.ndarray
    refused: list[tuple[np.ndarray, float]]


def propose(
    domain: Domain,
    spec: AdaptiveSpec,
    U: np.ndarray,
    y: np.ndarray,
    U_all: np.ndarray,
    failed: np.ndarray,
    n: int,
    round_seed: int,
    gp=None,
    clf=None,
) -> Proposal:
    """The next n runs: the GP of (U, y) and the classifier of every run so far (each fitted
    here unless given), then picks by the goal's acquisition with the kriging believer. A pick
    whose P(trip) exceeds `max_trip_probability` is refused and the best candidate below it taken."""
    gp = gp if gp is not None else fit_regressor(U, y, spec.seed)
    clf = clf if clf is not None else fit_classifier(U_all, failed, spec.seed)
    cands = domain.sobol(CANDIDATES, round_seed)
    ivr_at = domain.sobol(IVR_POINTS, 10_000 + spec.seed)
    pf = p_fail(clf, cands, failed)
    allowed = pf <= spec.max_trip_probability
    picks, refused, refused_at = [], [], set()
    Ub, yb = U.copy(), y.copy()
    for _ in range(n):
        if not allowed.any():
            break
        s = scores(gp, spec.goal, spec.level, cands, ivr_at, float(yb.max()))
        top = int(np.argmax(s))
        if not allowed[top]:
            if pf[top] > spec.max_trip_probability and top not in refused_at:  # refused once
                refused_at.add(top)
                refused.append((cands[top], float(pf[top])))
            s = np.where(allowed, s, -np.inf)
            top = int(np.argmax(s))
        pick = cands[top]
        picks.append(pick)
        allowed[top] = False  # the same candidate is not picked twice in one batch
        Ub = np.vstack([Ub, pick])
        yb = np.append(yb, gp.predict(pick[None, :])[0])  # the believer: μ stands in for the result
        gp = fit_regressor(Ub, yb, spec.seed, kernel=gp.kernel_)
    return Proposal(np.asarray(picks).reshape(-1, domain.d), refused)


def accuracy(gp, goal: str, level: float, at: np.ndarray) -> float:
    """How well the goal is known now: for a map the RMS posterior σ over the domain (the
    quantity's units); for a contour the expected fraction of the domain on the wrong side of
    the level, mean Φ(−|μ − level|/σ); for a maximum σ at the best mean."""
    mu, sd = gp.predict(at, return_std=True)
    if goal == "map":
        return float(np.sqrt(np.mean(sd**2)))
    if goal == "contour":
        return float(np.mean(ndtr(-np.abs(mu - level) / np.clip(sd, 1e-12, None))))
    return float(sd[int(np.argmax(mu))])
