"""Fitting model parameters to measurements, shared by every system: ``hyde calibrate NAME DATA``.

A calibration model (one per system, e.g. optimize/cabin_calibration.py) states the parameters it
fits (:class:`FitParameter`: SI name, bounds, optional Gaussian prior), the CSV columns its data
needs and their physical ranges (:class:`Limits`), and ``predict(theta, data)``: the model's
prediction of every measured point as a CasADi expression of the parameters, from the same model
the optimiser uses.  :func:`fit` minimises

    1/2 sum_i ((predicted_i - measured_i) / sigma_i)^2 + 1/2 sum_j ((theta_j - prior_j) / prior_sd_j)^2

with Ipopt and exact derivatives from several starts, and reports (:class:`Fit`): whether it
converged off its bounds (the Gauss-Newton step from its end, STEP_TOLERANCE), the estimates with
95 % intervals by profile likelihood (:func:`profile_intervals`) beside the Gauss-Newton ones,
what the data alone determine (:func:`data_alone_variance`, :func:`data_valleys`) and where the
priors dominate, the correlation, every point's residual, and the chi-square test of the
residuals against the sigmas (P_MISSING).  :func:`synthetic_coverage` measures how often the
intervals cover a known truth.

Data files are UTF-8 CSV with a header of ``name [unit]`` columns (``frequency [Hz]``,
``damping [%]``); :func:`read_measurements` converts the units it knows to the model's and
refuses, in one line naming the file, the line and the column, what it cannot use.  A fit that
converged writes ``--config`` files with a ``[calibration]`` table marking it so
(:func:`config_text`), which :func:`require_converged` checks where ``hyde optimize`` reads them.
"""
from __future__ import annotations

import csv
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from design.contract.schema import DIMENSIONLESS, Field

UNITS = {"Hz": ("frequency", 1.0), "%": ("ratio", 0.01), "-": ("ratio", 1.0),
         "s": ("time", 1.0), "ms": ("time", 1e-3), "Pa": ("pressure", 1.0), "kPa": ("pressure", 1e3),
         "MPa": ("pressure", 1e6), "bar": ("pressure", 1e5), "m": ("length", 1.0), "mm": ("length", 1e-3),
         "rad": ("angle", 1.0), "deg": ("angle", math.pi / 180.0), "V": ("voltage", 1.0), "V^2": ("voltage^2", 1.0),
         "N": ("force", 1.0), "kN": ("force", 1e3),
         "1/s": ("rate", 1.0), "rad/s": ("rate", 1.0)}
"""Units a data file may use: (quantity, factor to the quantity's SI unit; a fraction for %)."""
Z95 = 1.959964


class DataError(ValueError):
    """A measurement file that cannot be used; the message names the file, the column or row and why."""


@dataclass(frozen=True)
class FitParameter:
    """A parameter the calibration fits: SI name, bounds, and an optional Gaussian prior."""

    name: str
    unit: str
    lower: float
    upper: float
    nominal: float
    description: str
    prior_mean: float | None = None
    prior_sd: float | None = None


@dataclass(frozen=True)
class Limits:
    """The physical range of a data column, in the column's SI unit; ``why`` says where it comes from."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    why: str = ""

    def holds(self, value: float) -> bool:
        """Whether ``value`` (SI) lies in the range."""
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def text(self, factor: float, unit: str) -> str:
        """The range in a file's unit (``factor``: the file's unit per SI unit)."""
        parts = []
        if math.isfinite(self.low):
            parts.append(f"{'above' if self.low_open else 'at least'} {self.low * factor:g}")
        if math.isfinite(self.high):
            parts.append(f"{'below' if self.high_open else 'at most'} {self.high * factor:g}")
        return " and ".join(parts) + (f" {unit}" if unit not in ("-", "") else "")


def _decode(path: Path) -> str:
    """The file's text; DataError naming the line and the column of the first byte that is not UTF-8."""
    raw = path.read_bytes()
    try:
        return raw.decode("utf-8-sig")  # a spreadsheet's byte-order mark is UTF-8 too
    except UnicodeDecodeError as exc:
        start = raw.rfind(b"\n", 0, exc.start) + 1
        line, column = raw[:exc.start].count(b"\n") + 1, raw[start:exc.start].count(b",") + 1
        raise DataError(f"{path}: line {line}, column {column}: byte 0x{raw[exc.start]:02x} is not UTF-8 text; "
                        f"save the file as UTF-8") from None


def _header(path: Path, line: int, cells: list) -> dict:
    """{name: (index, unit)} of a header line; every column named once, with its unit in brackets."""
    header = {}
    for index, raw in enumerate(cells):
        cell = raw.strip()
        name, bracket, unit = cell.partition("[")
        name, unit = name.strip(), unit.strip()
        if not name:
            raise DataError(f"{path}: line {line}, column {index + 1}: the header cell {cell!r} names no column")
        if not bracket or not unit.endswith("]") or not unit[:-1].strip():
            raise DataError(f"{path}: line {line}, column '{name}': no unit in brackets; write '{name} [unit]', "
                            f"and '[-]' or '[%]' for a dimensionless column")
        if name in header:
            raise DataError(f"{path}: line {line}, column '{name}': named twice (columns {header[name][0] + 1} "
                            f"and {index + 1}); each column once")
        header[name] = (index, unit[:-1].strip())
    return header


def read_measurements(path, columns: dict, limits: dict | None = None) -> dict:
    """{column: SI values} from a UTF-8 CSV whose header names every column with its unit in
    brackets (``name [unit]``; ``[-]`` or ``[%]`` for a dimensionless one) and includes each of
    ``columns`` ({name: SI unit}); ``limits`` ({name: Limits}) the physical range of a column.
    DataError, one line naming the file, the line and the column, for: a missing file, a byte
    that is not UTF-8, a header cell with no name or no unit, a column named twice, a missing
    column, a unit it cannot convert, no data rows, a row with more or fewer cells than the
    header, a cell that is not a finite number or is outside its column's limits."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    reader = csv.reader(_decode(path).splitlines())
    rows = [(reader.line_num, r) for r in reader if any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise DataError(f"{path}: no header line")
    (head_line, head), rows = rows[0], rows[1:]
    header = _header(path, head_line, head)
    for name, si_unit in columns.items():
        if name not in header:
            raise DataError(f"{path}: line {head_line}: missing column '{name} [{si_unit}]'; the header has: "
                            f"{', '.join(c.strip() for c in head)}")
        unit = header[name][1]
        if unit not in UNITS or UNITS[unit][0] != UNITS[si_unit][0]:
            same = [u for u, (q, _) in UNITS.items() if q == UNITS[si_unit][0]]
            raise DataError(f"{path}: line {head_line}, column '{name}': unit [{unit}] does not parse as a "
                            f"{UNITS[si_unit][0]}; allowed: {', '.join(same)}")
    if not rows:
        raise DataError(f"{path}: line {head_line}: the header has no data rows below it")
    for line, row in rows:
        if len(row) != len(head):
            raise DataError(f"{path}: line {line}, column {min(len(row), len(head)) + 1}: {len(row)} cells, "
                            f"the header has {len(head)}")
    out = {}
    for name, si_unit in columns.items():
        index, unit = header[name]
        factor = UNITS[unit][1] / UNITS[si_unit][1]
        limit = (limits or {}).get(name)
        values = []
        for line, row in rows:
            try:
                value = float(row[index])
            except ValueError:
                raise DataError(f"{path}: line {line}, column '{name}': {row[index]!r} is not a number") from None
            if not math.isfinite(value):
                raise DataError(f"{path}: line {line}, column '{name}': {value} is not a finite number")
            if limit is not None and not limit.holds(value * factor):
                raise DataError(f"{path}: line {line}, column '{name}': {row[index].strip()} [{unit}] is out of "
                                f"range; allowed: {limit.text(1.0 / factor, unit)} ({limit.why})")
            values.append(value * factor)
        out[name] = np.array(values)
    return out


STEP_TOLERANCE = 1e-3
"""A fit has converged when the Gauss-Newton step from its end, in the metric of the estimates'
covariance (J'J)^-1, is shorter than this: the estimates would move by less than 0.001 sd."""
P_MISSING = 0.01
"""The chi-square test's threshold: a fit whose chi-square is exceeded by chance less often than this
(p < 0.01) is judged "physics is missing"; data made by the model at its stated sigma is judged
so 1 % of the time."""


@dataclass
class Fit:
    """The fitted parameters, their approximate 95 % intervals and correlation, each point's residual,
    whether the fit converged off its bounds and the chi-square test of its residuals against the sigmas."""

    parameters: list
    estimates: dict
    half_widths: dict
    correlation: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray
    sigma: np.ndarray
    labels: list
    status: str
    starts: int
    cost: float
    prior_cost: float = 0.0
    step_sd: float = 0.0
    data_half_widths: dict = field(default_factory=dict)
    intervals: dict = field(default_factory=dict)
    valleys: list = field(default_factory=list)
    data_intervals: dict = field(default_factory=dict)  # the data alone's 95 % intervals (data_alone_intervals)
    data_sha256: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def residuals(self) -> np.ndarray:
        """Predicted - measured, in the measurement's unit."""
        return self.predicted - self.measured

    def interval(self, name: str) -> tuple[float, float]:
        """The 95 % interval of ``name``: the profile likelihood's when the fit has it, else the
        Gauss-Newton estimate +- half-width."""
        if name in self.intervals:
            return self.intervals[name]
        return self.estimates[name] - self.half_widths[name], self.estimates[name] + self.half_widths[name]

    @property
    def n_priors(self) -> int:
        """How many parameters carry a prior: each counts as one more measurement in chi-square."""
        return sum(p.prior_mean is not None for p in self.parameters)

    @property
    def chi2(self) -> float:
        """Twice the cost: the sum of squared normalised residuals, the priors' included."""
        return 2.0 * self.cost

    @property
    def dof(self) -> int:
        """Degrees of freedom: points + priors - fitted parameters (a prior is one more measurement
        of its parameter, so it adds a residual and a degree of freedom)."""
        return len(self.measured) + self.n_priors - len(self.parameters)

    @property
    def p_value(self) -> float:
        """P(chi2 >= the fit's) for data the model made at the stated sigmas and priors."""
        from scipy.stats import chi2

        return float(chi2.sf(self.chi2, self.dof)) if self.dof > 0 else float("nan")

    @property
    def explains_data(self) -> bool:
        """The chi-square test passes: p >= P_MISSING."""
        return self.p_value >= P_MISSING

    @property
    def on_bound(self) -> list:
        """The parameters whose estimate ends on a bound (within 1e-6 of the range)."""
        return [p for p in self.parameters
                if min(self.estimates[p.name] - p.lower, p.upper - self.estimates[p.name]) <= 1e-6 * (p.upper - p.lower)]

    @property
    def prior_dominated(self) -> list:
        """The names of the parameters whose interval the prior more than the data decides: the
        interval is narrower than the data alone's by more than 1 / sqrt(2) (1 / var = 1 / var_data
        + 1 / var_prior, so the prior's information then exceeds the data's)."""
        spread = {p.name: np.ptp([v[i] for v in self.valleys]) if len(self.valleys) > 1 else 0.0
                  for i, p in enumerate(self.parameters)}
        return [p.name for p in self.parameters if p.prior_mean is not None
                and (self.half_widths[p.name] < self.data_half_widths.get(p.name, 0.0) / math.sqrt(2.0)
                     or spread[p.name] > 2.0 * self.half_widths[p.name])]

    @property
    def converged(self) -> bool:
        """One more Gauss-Newton step from where Ipopt stopped would move the estimates by less than
        STEP_TOLERANCE of their standard deviations.  Ipopt's own test is on the gradient, whose
        scale is 1 / sigma^2: a model whose cost is noisy at 1e-7 (the cabin's) stalls its line
        search short of any fixed tol when the sigmas are small, at estimates that are converged."""
        return self.step_sd <= STEP_TOLERANCE

    @property
    def failure(self) -> str | None:
        """Why the estimates are not usable (the solver stopped short, or a parameter is on a bound), or None."""
        if self.on_bound:
            p = self.on_bound[0]
            unit = f" {p.unit}" if p.unit else ""
            return (f"{p.name} = {self.estimates[p.name]:.4g}{unit} ends on a bound of its range "
                    f"{p.lower:g} to {p.upper:g}{unit}: the data ask for a value the model does not allow")
        if not self.converged:
            return (f"the fit did not converge (Ipopt: {self.status}; the Gauss-Newton step from its end is "
                    f"{self.step_sd:.2g} standard deviations, above {STEP_TOLERANCE:g})")
        return None

    @property
    def verdict(self) -> str:
        """The chi-square test's verdict: "the model explains the data" or "physics is missing (p = ...)"."""
        return (f"the model explains the data (p = {self.p_value:.2g} >= {P_MISSING:g})" if self.explains_data
                else f"physics is missing (p = {self.p_value:.2g} < {P_MISSING:g})")

    def goodness(self) -> str:
        """The chi-square test in one line, with its verdict."""
        data = self.chi2 - 2.0 * self.prior_cost
        return (f"chi2 = {self.chi2:.3g} on {self.dof} degrees of freedom ({len(self.measured)} points + {self.n_priors} "
                f"priors - {len(self.parameters)} parameters; data {data:.3g}, priors {2.0 * self.prior_cost:.3g}), "
                f"reduced {self.chi2 / max(self.dof, 1):.3g}: {self.verdict}")

    def lines(self, unit: str = "", factor: float = 1.0) -> list[str]:
        """The report: each estimate with its interval, the correlation, each point's residual, the chi-square test."""
        out = [f"fit: {self.status}, best of {self.starts} starts, cost {self.cost:.4g}, Gauss-Newton step from "
               f"the end {self.step_sd:.2g} sd ({'converged' if self.converged else 'NOT CONVERGED'})"]
        bound, dominated = {p.name for p in self.on_bound}, set(self.prior_dominated)
        for p in self.parameters:
            est, hw = self.estimates[p.name], self.half_widths[p.name]
            prior = ""
            if p.prior_mean is not None:
                alone = self.data_half_widths.get(p.name, math.nan)
                hull = self.data_intervals.get(p.name)
                prior = (f" (prior {p.prior_mean:.4g} +- {p.prior_sd:.3g}; the data alone +- "
                         + (f"{alone:.2g}" if math.isfinite(alone) else "inf: they do not determine it")
                         + (f", in {hull[0]:.4g} to {hull[1]:.4g} by profile" if hull else "")
                         + ("; THE PRIOR DOMINATES: the interval holds if the prior does, the data alone's "
                            "whether or not" if p.name in dominated else "") + ")")
            shown = (f"in {self.intervals[p.name][0]:.4g} to {self.intervals[p.name][1]:.4g} {p.unit} (95 %, profile "
                     f"likelihood; Gauss-Newton +- {hw:.2g})" if p.name in self.intervals else f"+- {hw:.2g} {p.unit} (95 %)")
            out.append(f"  {p.name} = {est:.4g} {shown}{prior}{' AT A BOUND' if p.name in bound else ''}")
        if len(self.valleys) > 1:
            out.append(f"  the data alone have {len(self.valleys)} valleys within the 95 % limit, the priors choose: "
                       + "; ".join("(" + ", ".join(f"{v:.4g}" for v in valley) + ")" for valley in self.valleys)
                       + " (" + ", ".join(p.name for p in self.parameters) + ")")
        if len(self.parameters) > 1:
            names = [p.name for p in self.parameters]
            out.append("  correlation: " + "; ".join(f"{names[i]} / {names[j]} {self.correlation[i, j]:+.2f}"
                                                    for i in range(len(names)) for j in range(i + 1, len(names))))
        for label, m, r, s in zip(self.labels, self.measured, self.residuals, self.sigma):
            out.append(f"  {label}: measured {m * factor:.4g} {unit}, fitted {(m + r) * factor:.4g} {unit}, "
                       f"residual {r * factor:+.3g} {unit} ({r / s:+.2f} sigma)")
        out.append(f"  {self.goodness()}")
        return out


def fit(parameters: list, predict, measured, sigma, labels, *, starts: int = 6, seed: int = 0,
        hessian: str = "exact", max_iterations: int = 300, profile: bool = False, valleys: bool | None = None) -> Fit:
    """Fit ``parameters`` so that ``predict(theta)`` (theta: name -> MX, SI) meets ``measured``
    (weights 1 / ``sigma``); ``starts`` starts (the priors' means or the bounds' midpoints first,
    then uniform draws of ``seed``); the lowest cost wins.  ``hessian`` "exact" or
    "limited-memory" (Ipopt's quasi-Newton, for predictions whose second derivatives are costly,
    e.g. long simulations; the gradients and the intervals' Jacobian stay exact); ``max_iterations``
    Ipopt's limit per start (a start stopped by it is a fit that did not converge); ``profile``:
    also each parameter's 95 % interval by profile likelihood (:func:`profile_intervals`);
    ``valleys`` (default: as ``profile``): also look for other valleys of the data alone
    (:func:`data_valleys`)."""
    if hessian not in ("exact", "limited-memory"):
        raise ValueError(f"hessian = {hessian!r} is not allowed; choose one of: exact, limited-memory")
    n = len(parameters)
    if len(measured) < n + 1:
        raise DataError(f"{len(measured)} measured points cannot fit {n} parameters; allowed: at least {n + 1} "
                        f"points (one more than the parameters, so that the scatter can be judged)")
    y = ca.MX.sym("theta", n)
    theta = {p.name: y[i] * p.nominal for i, p in enumerate(parameters)}
    residual = (predict(theta) - ca.DM(measured)) / ca.DM(sigma)
    priors = [(theta[p.name] - p.prior_mean) / p.prior_sd for p in parameters if p.prior_mean is not None]
    rows = ca.vertcat(residual, *priors)
    options = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-10,
               "ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": 5,  # convergence: STEP_TOLERANCE
               "ipopt.hessian_approximation": hessian, "ipopt.max_iter": int(max_iterations),
               # SX expansion evaluates a small model 10x faster (the cabin's fit with its profiles: 0.9 s
               # against 9 s); a long simulation, the reason for a limited-memory Hessian, would expand
               # into millions of nodes
               "expand": hessian == "exact"}
    solver = ca.nlpsol("hyde_calibrate", "ipopt", {"x": y, "f": 0.5 * ca.sumsqr(rows)}, options)
    lower = np.array([p.lower / p.nominal for p in parameters])
    upper = np.array([p.upper / p.nominal for p in parameters])
    first = np.array([(p.prior_mean if p.prior_mean is not None else 0.5 * (p.lower + p.upper)) / p.nominal
                      for p in parameters])
    rng = np.random.default_rng(seed)
    best = None
    for k in range(starts):
        x0 = first if k == 0 else rng.uniform(lower, upper)
        sol = solver(x0=x0, lbx=lower, ubx=upper)
        cost = float(sol["f"]) if math.isfinite(float(sol["f"])) else math.inf  # a start that ended in NaN loses
        if best is None or cost < best[3]:
            best = (sol, str(solver.stats()["return_status"]), int(solver.stats()["iter_count"]), cost)
    sol, status, iterations, _ = best
    x = np.array(sol["x"]).ravel()
    jac, r = (np.array(v) for v in ca.Function("fit_rows", [y], [ca.jacobian(rows, y), rows])(x))
    finite = bool(np.all(np.isfinite(jac)) and np.all(np.isfinite(r)))
    if not finite:  # e.g. Ipopt's Invalid_Number_Detected: a failed fit, reported with no intervals
        jac = np.zeros_like(jac)
    step = np.linalg.lstsq(jac, -r.ravel(), rcond=None)[0] if finite else None  # the Gauss-Newton step from the end
    step_sd = float(np.linalg.norm(jac @ step)) if finite and np.all(np.isfinite(step)) else math.inf
    values = np.array(ca.Function("fit_prediction", [y], [predict(theta)])(x)).ravel()
    prior_cost = 0.5 * sum((x[i] * p.nominal - p.prior_mean) ** 2 / p.prior_sd ** 2
                           for i, p in enumerate(parameters) if p.prior_mean is not None)
    dof = max(len(measured) + len(priors) - n, 1)
    scale = max(1.0, 2.0 * float(sol["f"]) / dof)  # reduced chi^2: the fit's own scatter if it exceeds sigma
    cov = np.linalg.pinv(jac.T @ jac) * scale
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sd_data = np.sqrt(data_alone_variance(jac[:len(measured)]) * scale)
    profiled, found = {}, []
    profile, valleys = profile and finite, (profile if valleys is None else valleys) and finite
    if profile:
        fixed = ca.nlpsol("hyde_profile", "ipopt", {"x": y, "f": 0.5 * ca.sumsqr(rows)}, {**options, "ipopt.max_iter": 60})
        profiled = profile_intervals(parameters, fixed, x, Z95 * sd, float(sol["f"]), lower, upper, scale)
    data_intervals = {}
    if valleys and priors:
        data_only = ca.nlpsol("hyde_data_only", "ipopt", {"x": y, "f": 0.5 * ca.sumsqr(residual)}, options)
        points = data_valleys(data_only, x, lower, upper, scale, max(starts, VALLEY_STARTS), seed)
        found = [[float(v * p.nominal) for v, p in zip(point, parameters)] for point in points]
        if profile:
            data_intervals = data_alone_intervals(parameters, residual, y, points, lower, upper, options)
    corr = cov / np.outer(np.where(sd > 0, sd, 1.0), np.where(sd > 0, sd, 1.0))
    nominal = np.array([p.nominal for p in parameters])
    return Fit(list(parameters), {p.name: float(x[i] * p.nominal) for i, p in enumerate(parameters)},
               {p.name: float(Z95 * sd[i] * p.nominal) for i, p in enumerate(parameters)}, corr, values,
               np.asarray(measured, dtype=float), np.asarray(sigma, dtype=float), list(labels), status, starts,
               float(sol["f"]), float(prior_cost), step_sd,
               {p.name: float(Z95 * sd_data[i] * p.nominal) for i, p in enumerate(parameters)}, profiled,
               found, data_intervals=data_intervals, extra={"nominal": nominal.tolist(), "iterations": iterations})


VALLEY_STARTS = 24
"""Starts of the data-only fit that looks for a second valley (:func:`data_valleys`).  With the
cabin's truth far from the priors (50 ms, gains 1.5 / 0.6) at 0.2 % noise the data-alone
interval (:func:`data_alone_intervals`) covered the gains 16 of 20 times (seed 24) over the
valleys 8 starts found, 19 over those of 24."""


def data_valleys(data_only, x, lower, upper, scale: float, starts: int, seed: int) -> list:
    """The distinct minima of the data-only cost (no priors) within Z95^2 / 2 (x ``scale``) of the
    lowest, from the fit's estimate ``x`` and ``starts`` - 1 uniform starts (scaled vectors), the
    lowest first; distinct when some parameter differs by 5 % of its range.  More than one means
    the data alone do not decide between them and the priors do (the cabin's two valve gains
    can trade places)."""
    rng = np.random.default_rng(seed + 1)
    found = []
    for k in range(starts):
        sol = data_only(x0=x if k == 0 else rng.uniform(lower, upper), lbx=lower, ubx=upper)
        found.append((float(sol["f"]), np.array(sol["x"]).ravel()))
    found.sort(key=lambda item: item[0])
    limit = found[0][0] + 0.5 * Z95 ** 2 * scale
    out = []
    for f, point in found:
        if f <= limit and all(np.max(np.abs(point - q) / (upper - lower)) > 0.05 for q in out):
            out.append(point)
    return out


def profile_intervals(parameters, solver, x, half_widths, f_min: float, lower, upper, scale: float) -> dict:
    """{name: (low, high)} in SI: each parameter's 95 % interval by profile likelihood, the values
    at which the cost minimised over the other parameters (``solver`` with the parameter fixed by
    its bounds) exceeds ``f_min`` by Z95^2 / 2 (x ``scale``, the reduced chi-square when it
    exceeds 1).  Where the cost is not quadratic (the cabin's delay and valve gains trade along a
    curved valley) the Gauss-Newton ellipse is too narrow on one side and too wide on the other:
    the issue's truth at 0.2 % noise lay 1.7 Gauss-Newton half-widths out, inside the profile's
    interval.  Each end starts at the Gauss-Newton end (scaled, ``half_widths``) and is found by
    the quadratic secant v <- est + (v - est) sqrt(limit / rise), at most 6 fixed fits, to 5 % of
    the rise; an end past a bound stays on the bound."""
    target = 0.5 * Z95 ** 2 * scale
    out = {}
    for i, p in enumerate(parameters):
        ends, others = [], x.copy()
        for side in (-1.0, 1.0):
            bound = lower[i] if side < 0 else upper[i]
            v = float(np.clip(x[i] + side * max(half_widths[i], 1e-9), lower[i], upper[i]))
            for _ in range(6):
                lbx, ubx = lower.copy(), upper.copy()
                lbx[i] = ubx[i] = v
                x0 = others.copy()
                x0[i] = v
                sol = solver(x0=x0, lbx=lbx, ubx=ubx)
                rise, others = max(float(sol["f"]) - f_min, 1e-12), np.array(sol["x"]).ravel()
                if abs(rise - target) <= 0.05 * target or (v == bound and rise < target):
                    break
                v = float(np.clip(x[i] + (v - x[i]) * math.sqrt(target / rise), lower[i], upper[i]))
            ends.append(v * p.nominal)
        out[p.name] = (float(ends[0]), float(ends[1]))
    return out


def data_alone_intervals(parameters, residual, y, points, lower, upper, options) -> dict:
    """{name: (low, high)} in SI: each parameter's 95 % interval from the data alone, the hull of
    the profile-likelihood intervals (:func:`profile_intervals`, no priors) about every valley of
    the data-only cost within the 95 % limit (``points``, scaled vectors, :func:`data_valleys`),
    each rise measured from the lowest valley and scaled by the data-only reduced chi-square when
    it exceeds 1.  Where the priors dominate this is the interval that does not lean on them: on
    the cabin's synthetic data with the truth 2-3 prior standard deviations out (50 ms, 1.5 / 0.6,
    0.2 % noise) it covered the truth in 19 of 20 draws per parameter, the prior's in 5-18."""
    cost = 0.5 * ca.sumsqr(residual)
    fixed = ca.nlpsol("hyde_data_profile", "ipopt", {"x": y, "f": cost}, {**options, "ipopt.max_iter": 60})
    rows = ca.Function("hyde_data_rows", [y], [cost, ca.jacobian(residual, y)])
    evaluated = [(float(c), np.array(j)) for c, j in (rows(point) for point in points)]
    f_min = min(c for c, _ in evaluated)
    dof = residual.numel() - len(parameters)
    scale = max(1.0, 2.0 * f_min / dof) if dof > 0 else 1.0
    out = {}
    for point, (_, jac) in zip(points, evaluated):
        half = Z95 * np.sqrt(np.maximum(np.diag(np.linalg.pinv(jac.T @ jac)), 0.0) * scale)
        for name, (low, high) in profile_intervals(parameters, fixed, point, half, f_min, lower, upper, scale).items():
            before = out.get(name, (math.inf, -math.inf))
            out[name] = (min(before[0], low), max(before[1], high))
    return out


def data_alone_variance(jac) -> np.ndarray:
    """The diagonal of (J'J)^-1 of the data's rows ``jac`` alone: inf for a parameter with a part
    in a direction the data do not determine (an eigenvalue of J'J below 1e-12 of the largest)."""
    w, v = np.linalg.eigh(jac.T @ jac)
    null = w <= 1e-12 * max(float(w.max()), 1e-300)
    var = (v[:, ~null] ** 2) @ (1.0 / w[~null])
    return np.where(np.any(v[:, null] ** 2 > 1e-12, axis=1), np.inf, var)


def synthetic_coverage(parameters, predict, truth, sigma: float, draws: int, seed: int = 0,
                       profile: bool = True, valleys: bool = False) -> dict:
    """How often the 95 % intervals cover a known truth: ``draws`` fits (one start, the priors') to
    data the model ``predict`` made at ``truth`` (a dict, or a function of a numpy Generator that
    draws one) with Gaussian noise of standard deviation ``sigma`` at each point.  Returns, per
    parameter, the draws whose interval (the profile likelihood's with ``profile``, else the
    Gauss-Newton one) covers the truth ("covered"), those whose Gauss-Newton interval does
    ("covered_gauss_newton"), the draws the prior dominates ("prior_dominated") and the mean error
    ("bias"), and the failed fits ("failed"); ``valleys``: the prior-dominance flag includes the
    data's second valleys (:func:`data_valleys`, VALLEY_STARTS more fits a draw), and with
    ``profile`` the draws whose data-alone interval (:func:`data_alone_intervals`) covers the
    truth ("covered_data_alone")."""
    rng = np.random.default_rng(seed)
    names = [p.name for p in parameters]
    covered, gauss_newton, dominated = dict.fromkeys(names, 0), dict.fromkeys(names, 0), dict.fromkeys(names, 0)
    alone = dict.fromkeys(names, 0)
    error = dict.fromkeys(names, 0.0)
    failed = 0
    for _ in range(draws):
        true = truth(rng) if callable(truth) else truth
        clean = np.array(ca.DM(predict(true))).ravel()
        result = fit(parameters, predict, clean + rng.normal(0.0, sigma, clean.size), np.full(clean.size, sigma),
                     [""] * clean.size, starts=1, profile=profile, valleys=valleys)
        failed += result.failure is not None
        for name in names:
            low, high = result.interval(name)
            covered[name] += low <= true[name] <= high
            gauss_newton[name] += abs(result.estimates[name] - true[name]) <= result.half_widths[name]
            dominated[name] += name in result.prior_dominated
            if name in result.data_intervals:
                alone[name] += result.data_intervals[name][0] <= true[name] <= result.data_intervals[name][1]
            error[name] += (result.estimates[name] - true[name]) / draws
    return {"draws": draws, "covered": covered, "covered_gauss_newton": gauss_newton, "prior_dominated": dominated,
            "covered_data_alone": alone, "bias": error, "failed": failed}


def calibrate(model, path=None, *, starts: int = 6):
    """(data, fit, simulated) of a calibration model (optimize.cabin_calibration,
    optimize.flexjoint_calibration) on the CSV at ``path`` (default: its shipped data): the fit of
    its PARAMETERS to its observations, and its nonlinear cross-check at the estimates.  DataError
    naming the file for fewer rows than the parameters + 1."""
    path = Path(path) if path is not None else Path(str(model.shipped_data_path()))
    data = model.load(path)
    measured, sigma = model.observations(data)
    k = len(model.PARAMETERS)
    if len(measured) < k + 1:
        raise DataError(f"{path}: {len(measured)} data row{'s' if len(measured) != 1 else ''}; calibrating "
                        f"{model.NAME} fits {k} parameters and needs at least {k + 1} rows")
    result = fit(list(model.PARAMETERS), model.predictor(data), measured, sigma, model.labels(data), starts=starts,
                 hessian=getattr(model, "HESSIAN", "exact"), profile=getattr(model, "PROFILE", True))
    return data, result, np.asarray(model.simulated(data, result.estimates))


def file_sha256(path) -> str:
    """The SHA-256 of a file's bytes: result files record which data a calibration came from."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(v)) if isinstance(v, float) else repr(v)


def params_toml(table: dict, calibration: dict) -> str:
    """The calibration's record: ``[parameters]`` (the estimates, SI) and ``[calibration]`` (where the
    values came from, and the converged marker)."""
    lines = ["# written by hyde calibrate: the estimates and where they came from", "[parameters]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    lines += ["", calibration_toml(calibration)]
    return "\n".join(lines)


MARKER = ("system", "data", "data_sha256", "status", "converged", "p_value", "model_explains_data")
"""The keys of a calibration's ``[calibration]`` table in the ``--config`` file it writes."""
MARKER_SCHEMA = {"calibration": {
    "system": Field("system", "", str, description="the system calibrated"),
    "data": Field("data", "", str, description="the data file as given"),
    "data_sha256": Field("data_sha256", "", str, description="the SHA-256 of the data file"),
    "status": Field("status", "", str, description="Ipopt's status of the fit"),
    "converged": Field("converged", "", bool, description="the fit converged, no parameter on a bound"),
    "p_value": Field("p_value", DIMENSIONLESS, float, 0.0, 1.0, description="the chi-square test's p-value"),
    "model_explains_data": Field("model_explains_data", "", bool, description=f"p >= {P_MISSING:g}"),
}}
"""The ``[calibration]`` table a ``--config`` file may carry (validated with the System's tables)."""


def calibration_toml(calibration: dict) -> str:
    """The ``[calibration]`` table of ``calibration`` (a dict holding at least MARKER's keys)."""
    return "\n".join(["[calibration]"] + [f"{k} = {_toml_value(v)}" for k, v in calibration.items()]) + "\n"


def marker_toml(calibration: dict) -> str:
    """The ``[calibration]`` table of a ``--config`` file: MARKER's keys of ``calibration``."""
    return calibration_toml({k: calibration[k] for k in MARKER})


def fitted_distribution(result: Fit) -> dict:
    """The fit as a distribution certification can draw from (design.fitted_draw): per parameter
    the estimate (the median) and the standard deviations below and above it, the 95 % interval's
    halves / Z95 (the profile likelihood's, lopsided where the cost is; the Gauss-Newton one
    otherwise), and the correlation matrix of the estimates."""
    out = {"parameters": {}, "correlation": np.asarray(result.correlation, dtype=float).tolist()}
    for p in result.parameters:
        low, high = result.interval(p.name)
        est = result.estimates[p.name]
        out["parameters"][p.name] = {"estimate": est, "sd_below": (est - low) / Z95, "sd_above": (high - est) / Z95}
    return out


def config_text(model, estimates: dict, calibration: dict, result: Fit | None = None) -> str:
    """A calibration model's ``--config`` file (its ``config_toml``) with the [calibration] marker;
    with the ``result`` of the fit, a model that has ``distribution_toml`` also writes the fitted
    distribution (:func:`fitted_distribution`) for certification to draw each record's rig from."""
    text = model.config_toml(estimates, calibration)
    if result is not None and hasattr(model, "distribution_toml"):
        text += "\n" + model.distribution_toml(fitted_distribution(result))
    return text + "\n" + marker_toml(calibration)


def require_converged(tables: dict, path) -> None:
    """Refuse, with one line (ConfigError), a ``--config`` file at ``path`` that comes from a calibration
    (it has a ``[calibration]`` table, or it starts as hyde calibrate's files do) unless its
    ``[calibration]`` says the fit converged.  Pops the table from ``tables`` (load_config's, read
    with MARKER_SCHEMA): it describes the file, not the case."""
    from design.contract.schema import ConfigError

    table = tables.pop("calibration", None)
    if table is None:
        with open(path, "rb") as fh:
            written_by_calibrate = fh.read(64).startswith(b"# written by hyde calibrate")
        if written_by_calibrate:
            raise ConfigError(f"{path}: written by hyde calibrate without [calibration] converged = true; "
                              f"run hyde calibrate again to make a usable file")
        return
    if "converged" not in table:
        raise ConfigError(f"{path}: [calibration] has no converged marker; only a fit that converged off its "
                          f"bounds makes a usable file (run hyde calibrate again)")
    if table["converged"] is not True:
        raise ConfigError(f"{path}: calibration.converged = false (Ipopt: {table.get('status', 'unknown')}); a fit "
                          f"that did not converge, or ended on a bound, is not usable")
