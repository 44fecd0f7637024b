"""The studies of the ``hyde study`` command: a study's name and its script's module.

The systems and calibrations are registered in optimize.registry (re-exported here); a system
with no study script of its own gets ``hyde study NAME``, its sweep (studies.system_study).
This module imports nothing else, so that the command line and the tests can read it.
"""

from optimize.registry import CALIBRATIONS, SYSTEMS  # noqa: F401  (re-exported)

STUDIES = {
    "smsp-pareto": "studies.smsp_pareto",
    "smsp-batch": "studies.smsp_batch",
    "smsp-circuits": "studies.smsp_circuits",
    "smsp-design": "studies.smsp_design",
    "flexjoint": "studies.flexjoint_study",
    "cabin": "studies.cabin_study",
}
