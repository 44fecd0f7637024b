"""Fitting model parameters to measurements, shared by every system: ``hyde calibrate NAME DATA``.

A calibration model (one per system, e.g. optimize/cabin_calibration.py) states the parameters it
fits (:class:`FitParameter`: SI name, bounds, optional Gaussian prior), the CSV columns its data
needs, and ``predict(theta, data)``: the model's prediction of every measured point as a CasADi
expression of the parameters, from the same model the optimiser uses.  :func:`fit` minimises

    1/2 sum_i ((predicted_i - measured_i) / sigma_i)^2 + 1/2 sum_j ((theta_j - prior_j) / prior_sd_j)^2

with Ipopt and exact derivatives from several starts, and reports the estimates with approximate
95 % intervals from the Jacobian at the optimum (Gauss-Newton covariance), the parameters'
correlation, the residual of every point and a figure of measured against fitted.

Data files are CSV with a header of ``name [unit]`` columns (``frequency [Hz]``,
``damping [%]``); :func:`read_measurements` converts the units it knows to the model's.
"""
from __future__ import annotations

import csv
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

UNITS = {"Hz": ("frequency", 1.0), "%": ("ratio", 0.01), "-": ("ratio", 1.0), "": ("ratio", 1.0),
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


def read_measurements(path, columns: dict) -> dict:
    """{column: SI values} from a CSV whose header names each of ``columns`` ({name: SI unit}) as
    ``name [unit]``; DataError for a missing file or column, a unit it cannot convert, a cell that
    is not a finite number."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    with path.open(newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise DataError(f"{path}: no header line")
    header = {}
    for index, cell in enumerate(rows[0]):
        name, _, unit = cell.strip().partition("[")
        header[name.strip()] = (index, unit.rstrip("]").strip())
    out = {}
    for name, si_unit in columns.items():
        if name not in header:
            raise DataError(f"{path}: missing column '{name} [{si_unit}]'; the header has: {', '.join(rows[0])}")
        index, unit = header[name]
        if unit not in UNITS or UNITS[unit][0] != UNITS[si_unit][0]:
            same = [u for u, (q, _) in UNITS.items() if u and q == UNITS[si_unit][0]]
            raise DataError(f"{path}: column '{name}' has unit [{unit}], which does not parse as a "
                            f"{UNITS[si_unit][0]}; allowed: {', '.join(same)}")
        values = []
        for line, row in enumerate(rows[1:], start=2):
            try:
                value = float(row[index])
            except (IndexError, ValueError):
                raise DataError(f"{path}: line {line}, column '{name}': {row[index] if index < len(row) else ''!r} "
                                f"is not a number") from None
            if not math.isfinite(value):
                raise DataError(f"{path}: line {line}, column '{name}': {value} is not a finite number")
            values.append(value * UNITS[unit][1] / UNITS[si_unit][1])
        out[name] = np.array(values)
    return out


@dataclass
class Fit:
    """The fitted parameters, their approximate 95 % intervals and correlation, each point's residual."""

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
    data_sha256: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def residuals(self) -> np.ndarray:
        """Predicted - measured, in the measurement's unit."""
        return self.predicted - self.measured

    def lines(self, unit: str = "", factor: float = 1.0) -> list[str]:
        """The report: each estimate with its interval, the correlation, each point's residual."""
        out = [f"fit: {self.status}, best of {self.starts} starts, cost {self.cost:.4g}"]
        for p in self.parameters:
            est, hw = self.estimates[p.name], self.half_widths[p.name]
            prior = f" (prior {p.prior_mean:.4g} +- {p.prior_sd:.3g})" if p.prior_mean is not None else ""
            bound = " AT A BOUND" if min(est - p.lower, p.upper - est) <= 1e-6 * max(1.0, abs(est)) else ""
            out.append(f"  {p.name} = {est:.4g} +- {hw:.2g} {p.unit} (95 %){prior}{bound}")
        if len(self.parameters) > 1:
            names = [p.name for p in self.parameters]
            out.append("  correlation: " + "; ".join(f"{names[i]} / {names[j]} {self.correlation[i, j]:+.2f}"
                                                    for i in range(len(names)) for j in range(i + 1, len(names))))
        for label, m, r in zip(self.labels, self.measured, self.residuals):
            out.append(f"  {label}: measured {m * factor:.4g} {unit}, fitted {(m + r) * factor:.4g} {unit}, "
                       f"residual {r * factor:+.3g} {unit}")
        return out


def fit(parameters: list, predict, measured, sigma, labels, *, starts: int = 6, seed: int = 0,
        hessian: str = "exact") -> Fit:
    """Fit ``parameters`` so that ``predict(theta)`` (theta: name -> MX, SI) meets ``measured``
    (weights 1 / ``sigma``); ``starts`` starts (the priors' means or the bounds' midpoints first,
    then uniform draws of ``seed``); the lowest cost wins.  ``hessian`` "exact" or
    "limited-memory" (Ipopt's quasi-Newton, for predictions whose second derivatives are costly,
    e.g. long simulations; the gradients and the intervals' Jacobian stay exact)."""
    if hessian not in ("exact", "limited-memory"):
        raise ValueError(f"hessian = {hessian!r} is not allowed; choose one of: exact, limited-memory")
    n = len(parameters)
    if len(measured) + sum(p.prior_mean is not None for p in parameters) < n:
        raise DataError(f"{len(measured)} measured points cannot fit {n} parameters without priors; "
                        f"allowed: at least {n} points, or priors")
    y = ca.MX.sym("theta", n)
    theta = {p.name: y[i] * p.nominal for i, p in enumerate(parameters)}
    residual = (predict(theta) - ca.DM(measured)) / ca.DM(sigma)
    priors = [(theta[p.name] - p.prior_mean) / p.prior_sd for p in parameters if p.prior_mean is not None]
    rows = ca.vertcat(residual, *priors)
    solver = ca.nlpsol("hyde_calibrate", "ipopt", {"x": y, "f": 0.5 * ca.sumsqr(rows)},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-10,
                        "ipopt.hessian_approximation": hessian})
    lower = np.array([p.lower / p.nominal for p in parameters])
    upper = np.array([p.upper / p.nominal for p in parameters])
    first = np.array([(p.prior_mean if p.prior_mean is not None else 0.5 * (p.lower + p.upper)) / p.nominal
                      for p in parameters])
    rng = np.random.default_rng(seed)
    best = None
    for k in range(starts):
        x0 = first if k == 0 else rng.uniform(lower, upper)
        sol = solver(x0=x0, lbx=lower, ubx=upper)
        if best is None or float(sol["f"]) < float(best[0]["f"]):
            best = (sol, str(solver.stats()["return_status"]))
    sol, status = best
    x = np.array(sol["x"]).ravel()
    jac = np.array(ca.Function("fit_jacobian", [y], [ca.jacobian(rows, y)])(x))
    values = np.array(ca.Function("fit_prediction", [y], [predict(theta)])(x)).ravel()
    dof = max(len(measured) + len(priors) - n, 1)
    scale = max(1.0, 2.0 * float(sol["f"]) / dof)  # reduced chi^2: the fit's own scatter if it exceeds sigma
    cov = np.linalg.pinv(jac.T @ jac) * scale
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = cov / np.outer(np.where(sd > 0, sd, 1.0), np.where(sd > 0, sd, 1.0))
    nominal = np.array([p.nominal for p in parameters])
    return Fit(list(parameters), {p.name: float(x[i] * p.nominal) for i, p in enumerate(parameters)},
               {p.name: float(Z95 * sd[i] * p.nominal) for i, p in enumerate(parameters)}, corr, values,
               np.asarray(measured, dtype=float), np.asarray(sigma, dtype=float), list(labels), status, starts,
               float(sol["f"]), extra={"nominal": nominal.tolist()})


def calibrate(model, path=None, *, starts: int = 6):
    """(data, fit, simulated) of a calibration model (optimize.cabin_calibration,
    optimize.flexjoint_calibration) on the CSV at ``path`` (default: its shipped data): the fit of
    its PARAMETERS to its observations, and its nonlinear cross-check at the estimates."""
    data = model.load(Path(path) if path is not None else Path(str(model.shipped_data_path())))
    measured, sigma = model.observations(data)
    result = fit(list(model.PARAMETERS), model.predictor(data), measured, sigma, model.labels(data), starts=starts,
                 hessian=getattr(model, "HESSIAN", "exact"))
    return data, result, np.asarray(model.simulated(data, result.estimates))


def file_sha256(path) -> str:
    """The SHA-256 of a file's bytes: result files record which data a calibration came from."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def params_toml(table: dict, calibration: dict) -> str:
    """A parameter file: ``[parameters]`` (what ``hyde optimize --params`` reads) and ``[calibration]``
    (where the values came from)."""
    def fmt(v):
        return f'"{v}"' if isinstance(v, str) else repr(float(v)) if isinstance(v, float) else repr(v)

    lines = ["# written by hyde calibrate; [parameters] is read by hyde optimize --params", "[parameters]"]
    lines += [f"{k} = {fmt(v)}" for k, v in table.items()]
    lines += ["", "[calibration]"] + [f"{k} = {fmt(v)}" for k, v in calibration.items()]
    return "\n".join(lines) + "\n"


def read_params_file(path, fields: set, *, owner: str, measurement_only: tuple = ()) -> tuple[dict, dict]:
    """(the numbers of ``[parameters]``, what result.json records of the file: its path, SHA-256,
    ``[parameters]`` and ``[calibration]``) of a parameter file (``hyde optimize NAME --params``).

    Every key must name one of ``fields`` (of the dataclass ``owner``) or one of
    ``measurement_only`` (fitted to explain the data, not a model parameter: recorded, not
    returned); anything else, a value that is not a number or a file that is not TOML raises
    ResultFileError naming the file and the key."""
    from optimize.result_file import ResultFileError
    from design.contract.schema import tomllib

    where = str(path)
    try:
        table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ResultFileError(f"{where}: cannot read a TOML parameter file ({exc})") from None
    values = table.get("parameters")
    if not isinstance(values, dict):
        raise ResultFileError(f"{where}: missing table [parameters]")
    out = {}
    for key, value in values.items():
        if key not in fields and key not in measurement_only:
            raise ResultFileError(f"{where}: parameters.{key} is not a field of {owner}; allowed: {', '.join(sorted(fields))}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ResultFileError(f"{where}: parameters.{key} = {value!r} must be a finite number")
        if key in fields:
            out[key] = float(value)
    recorded = {"params_file": where, "params_sha256": file_sha256(path), "parameters": values,
                **dict(table.get("calibration", {}))}
    return out, recorded
