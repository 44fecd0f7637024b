"""The cabin rig's model fitted to its measured roll damping, seeds/003 sec. 4.2 (hyde calibrate cabin).

The prediction is the optimiser's own design damping (``design.systems.cabin_design.design_damping``):
the linear estimate 1 - |H| of the roll transmissibility (design/systems/cabin_linear.py) less the
damping the seal friction's reversal costs a test of that amplitude
(``design.systems.cabin_design.reversal_loss``), of the thesis's controller
(``design.systems.cabin_design.thesis_design``: P velocity loops with slow integral action, no delay
compensation), the controller the rig ran when its damping was measured.  Without the reversal
loss the fit's rig was 3.4 points short of its own prediction at 1 Hz in the nonlinear simulation
(6.9 points below the measured 48 %); with it every roll test is within 5 points there.  Fitted: the command delay and the two valve gains, with priors
from the thesis's own identification (delay 80 +- 10 ms, sec. 3.2.3; valve gains 1.1 and 0.9 of
eqs. 10-11, +-20 %: "the valve model was developed based on the mean response" of valves that
did not all respond alike, sec. 7).  The calibrated parameters are checked in the nonlinear
simulation (design/systems/cabin_sim.py) as well, and the report says how far it agrees.
"""
from __future__ import annotations

from dataclasses import replace
from importlib import resources

import casadi as ca
import numpy as np

from design.control import cabin_controllers as ctl
from design.systems import cabin_linear as lin
from design.systems.cabin import CabinParams
from design.systems.cabin_design import PADE_ORDER, CabinDesign, reversal_loss, thesis_design
from optimize.calibrate import FitParameter, Limits, read_measurements

NAME = "cabin"
COLUMNS = {"frequency": "Hz", "amplitude": "rad", "damping": "-", "sigma": "-"}  # the SI units they are read into
SHIPPED_DATA = "cabin_roll_damping_measured.csv"
PARAMETERS = (
    FitParameter("command_delay_s", "s", 0.03, 0.15, 0.08, "command-to-motion delay", 0.08, 0.010),
    FitParameter("valve_extend_gain", "", 0.2, 3.0, 1.1, "valve gain k of G_ve, extending", 1.1, 0.22),
    FitParameter("valve_retract_gain", "", 0.2, 3.0, 0.9, "valve gain k of G_vr, retracting", 0.9, 0.18),
)


def shipped_data_path():
    """The thesis's measured damping, shipped with hyde (design/systems/data)."""
    return resources.files("design.systems.data").joinpath(SHIPPED_DATA)


LIMITS = {
    "frequency": Limits(0.05, 5.0, why="the rig's roll tests"),
    "amplitude": Limits(0.0, np.radians(30.0), low_open=True,
                        why="a roll test's amplitude; the rig's are 2-6 deg, the roll model is linearised"),
    "damping": Limits(-1.0, 1.0, why="1 - upper / lower peak-to-peak roll rate is at most 100 %; below -100 % the "
                                     "cabin more than doubles the roll, an unstable loop, not a damping"),
    "sigma": Limits(0.0, low_open=True, why="the damping's standard uncertainty"),
}
"""Each column's physical range (SI: rad, fractions), checked row by row as the file is read."""


def load(path) -> dict:
    """The measurements of ``path``: frequencies [Hz], amplitudes [deg -> rad], damping and sigma
    [fractions], each within its LIMITS (DataError naming the file, the line and the column)."""
    return read_measurements(path, COLUMNS, LIMITS)


def rig_design(values: dict, base: CabinParams | None = None) -> CabinDesign:
    """The rig as measured: its parameters set to ``values`` (name -> SI value or MX), run by the
    thesis's controller as the thesis tuned it, on the nominal model (the gains do not follow
    the fitted valve gains: the rig ran one controller)."""
    nominal = thesis_design(base or CabinParams())
    return replace(nominal, params=nominal.params.with_values(**values))


def predictor(data: dict, base: CabinParams | None = None):
    """theta (name -> MX) -> the design model's damping at each measured test, thesis controller:
    the linear estimate at its frequency less the reversal loss at its amplitude."""
    fn = lin.roll_design_function(tuple(float(f) for f in data["frequency"]), (1.0,), PADE_ORDER, ctl.NO_COMPENSATOR)
    tests = [(float(np.degrees(a)), float(f)) for f, a in zip(data["frequency"], data["amplitude"])]

    def predict(theta):
        design = rig_design(theta, base)
        linear = fn(ca.vertcat(*design.params.to_list()), design.gains.to_list(), design.compensator.to_list())[0]
        return linear - ca.vertcat(*[reversal_loss(design.params, a, f) for a, f in tests])

    return predict


def simulated(data: dict, values: dict, base: CabinParams | None = None) -> np.ndarray:
    """The nonlinear simulation's damping at each measured test of :func:`rig_design` with ``values``
    (the delay rounded to the simulation's whole 1 ms steps)."""
    from design.systems import cabin_sim as sim

    values = {**values, **({"command_delay_s": round(values["command_delay_s"], 3)} if "command_delay_s" in values else {})}
    design = rig_design(values, base)
    return np.array([ctl.roll_rate_damping(sim.roll_test(design.params, design.gains, float(np.degrees(a)), float(f)))
                     for f, a in zip(data["frequency"], data["amplitude"])])


def labels(data: dict) -> list[str]:
    """One label per measured point: its frequency and amplitude."""
    return [f"{f:g} Hz, {np.degrees(a):g} deg" for f, a in zip(data["frequency"], data["amplitude"])]


def observations(data: dict):
    """(measured, sigma) the fit weighs: the damping and its uncertainty [fractions]."""
    return data["damping"], data["sigma"]


DISPLAY = ("roll damping", "%", 100.0)  # what the report and the figure show, in percent


CONFIG_FILE = "calibrated_config.toml"


def config_toml(estimates: dict, calibration: dict) -> str:
    """The calibrated rig as a ``hyde optimize cabin --config`` file (hyde calibrate writes it as
    CONFIG_FILE): the fitted delay and valve gains are the cabin System's [parameters] (the delay
    is designed for in whole milliseconds, design.systems.cabin_system.nominal_delay_s); where the
    fit came from is kept as a comment."""
    lines = ["# written by hyde calibrate cabin; read by hyde optimize cabin --config FILE",
             "# " + ", ".join(f"{k} = {v}" for k, v in calibration.items()),
             "[parameters]"] + [f"{k} = {float(v)!r}" for k, v in estimates.items()]
    return "\n".join(lines) + "\n"


def distribution_toml(distribution: dict) -> str:
    """The fitted distribution (optimize.calibrate.fitted_distribution) as the cabin System's [duty]
    table: rig_uncertainty = "fitted", each parameter's standard deviations below and above its
    estimate and the three correlations (design.systems.cabin_system.Duty), so that
    ``hyde optimize cabin --config`` certifies over the rig's fitted uncertainty."""
    from design.systems.cabin_system import FITTED, FITTED_RIG, PAIRS, SD_FIELDS

    params, corr = distribution["parameters"], distribution["correlation"]
    names = [p.name for p in PARAMETERS]
    assert tuple(names) == FITTED, (names, FITTED)
    lines = ["# the rig's fitted uncertainty: each certification record draws the delay and the valve gains",
             "# from this split normal about [parameters] (sd below / above: the 95 % interval's halves / 1.96)",
             "[duty]", f'rig_uncertainty = "{FITTED_RIG}"']
    for name in FITTED:
        below, above = SD_FIELDS[name]
        lines += [f"{below} = {float(params[name]['sd_below'])!r}", f"{above} = {float(params[name]['sd_above'])!r}"]
    lines += [f"{field} = {float(corr[i][j])!r}" for field, i, j in PAIRS]
    return "\n".join(lines) + "\n"
