"""The SMSP's static and record checks, moved to design/systems/smsp_checks.py (re-exported here
until the SMSP's own road is gone)."""
from design.systems.smsp_checks import *  # noqa: F401,F403
