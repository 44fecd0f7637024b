"""Co-design problems as CasADi NLPs, solved with Ipopt, and the verification of their optima.

``solve`` and ``codesign`` (Ipopt and its report, shared by every system), ``variables`` and
``constraints`` (named, scaled, with units); the SMSP's problem (``smsp``)
and its nonlinear check (``verify``); the cabin's calibration model (``cabin_calibration``);
``certify`` (the verdict over unseen records), ``pareto``, ``multistart`` and ``sensitivity``
for studies; ``result_file`` and ``result`` (the result file ``hyde verify`` reads).
"""
