"""The SMSP's nonlinear closed-loop simulation, moved to design/systems/smsp_simulate.py
(re-exported here until the SMSP's own road is gone)."""
from design.systems.smsp_simulate import *  # noqa: F401,F403
