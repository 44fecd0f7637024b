"""The cabin rig's model fitted to its measured roll damping, seeds/003 sec. 4.2 (hyde calibrate cabin).

The prediction is the optimiser's own linear estimate 1 - |H| of the roll transmissibility
(design/systems/cabin_linear.py) of the thesis's controller (``optimize.cabin.thesis_design``:
P velocity loops with slow integral action, no delay compensation), the controller the rig ran
when its damping was measured.  Fitted: the command delay and the two valve gains, with priors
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
from optimize.cabin import PADE_ORDER, CabinDesign, thesis_design
from optimize.calibrate import DataError, FitParameter, read_measurements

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


def load(path) -> dict:
    """The measurements of ``path``: frequencies [Hz], amplitudes [deg -> rad], damping and sigma
    [fractions]; DataError for a frequency outside 0.05-5 Hz or a sigma that is not positive."""
    data = read_measurements(path, COLUMNS)
    if np.any((data["frequency"] < 0.05) | (data["frequency"] > 5.0)):
        raise DataError(f"{path}: column 'frequency' must lie in 0.05 to 5 Hz (the rig's roll tests)")
    if np.any(data["sigma"] <= 0.0):
        raise DataError(f"{path}: column 'sigma' must be positive (the damping's measurement uncertainty)")
    return data


def rig_design(values: dict, base: CabinParams | None = None) -> CabinDesign:
    """The rig as measured: its parameters set to ``values`` (name -> SI value or MX), run by the
    thesis's controller as the thesis tuned it, on the nominal model (the gains do not follow
    the fitted valve gains: the rig ran one controller)."""
    nominal = thesis_design(base or CabinParams())
    return replace(nominal, params=nominal.params.with_values(**values))


def predictor(data: dict, base: CabinParams | None = None):
    """theta (name -> MX) -> the linear damping estimate at each measured frequency, thesis controller."""
    fn = lin.roll_design_function(tuple(float(f) for f in data["frequency"]), (1.0,), PADE_ORDER, ctl.NO_COMPENSATOR)

    def predict(theta):
        design = rig_design(theta, base)
        return fn(ca.vertcat(*design.params.to_list()), design.gains.to_list(), design.compensator.to_list())[0]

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
