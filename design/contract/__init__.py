"""The contract a system is written against, and the pieces it is made of.

A system module (``design/systems/<name>.py``) imports only from ``design``: its declared
tables and the :class:`~design.contract.system.System` base (``system``), the schema those
declarations generate (``schema``), its decision variables (``variables``), its named constraint
groups (``constraints``) and the checks that re-verify them in the nonlinear loop (``checks``).
``optimize/`` takes a System to a verdict; nothing here calls a solver.
"""
