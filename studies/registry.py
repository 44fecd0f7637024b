"""The registries of the ``hyde`` command line: systems, calibrations, studies.

A system written against the contract (design.contract.system: a module with a ``SYSTEM``)
needs nothing but its line in ``SYSTEMS``.  This module imports nothing, so that the command
line, the calibration app and the tests can all read it without importing each other.
"""

SYSTEMS = {
    "smsp": "design.systems.smsp_system",
    "flexjoint": "design.systems.flexjoint_system",
    "cabin": "design.systems.cabin_system",
    "servo": "design.systems.merritt_servo",
}
CALIBRATIONS = {"cabin": "optimize.cabin_calibration", "flexjoint": "optimize.flexjoint_calibration"}
STUDIES = {
    "smsp-pareto": "studies.smsp_pareto",
    "smsp-batch": "studies.smsp_batch",
    "smsp-circuits": "studies.smsp_circuits",
    "smsp-design": "studies.smsp_design",
    "flexjoint": "studies.flexjoint_study",
    "cabin": "studies.cabin_study",
}
