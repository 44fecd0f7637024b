"""The registry of systems and calibrations: a system's name and the module that holds it.

Every system is a contract module (design.contract.system: a module with a ``SYSTEM``) and
needs nothing but its line in ``SYSTEMS``: ``hyde optimize NAME``, ``hyde verify``, ``hyde
study NAME`` and ``hyde check`` are derived from it, and the tests take their list of systems
from here (tests/test_registered_systems.py).  This module imports nothing, so that the one
path, the command line and the tests can read it without importing each other.
"""

SYSTEMS = {
    "smsp": "design.systems.smsp_system",
    "flexjoint": "design.systems.flexjoint_system",
    "cabin": "design.systems.cabin_system",
    "servo": "design.systems.merritt_servo",
}
CALIBRATIONS = {"cabin": "optimize.cabin_calibration", "flexjoint": "optimize.flexjoint_calibration"}
