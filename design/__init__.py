"""Models of electro-hydraulic motion systems, each written once for floats and CasADi symbols.

``components`` (fluid, cylinder, valve, accumulator, pump, catalogue parts), ``control``
(controllers), ``profiles`` (motion records) and ``systems`` (the SMSP, flexible-joint and
forwarder-cabin models with their simulations); ``linear`` and ``smooth`` are the shared
arithmetic.
"""
