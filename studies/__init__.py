"""The ``hyde`` command line, the systems' applications and the studies, with what they share.

``cli`` (the ``hyde`` command), ``system_app`` (``hyde optimize`` and ``hyde verify`` of every
system), the studies (``smsp_pareto``, ``smsp_batch``,
``smsp_circuits``, ``smsp_design``, ``flexjoint_study``, ``cabin_study``) and ``demo``;
``runner`` (the resumable study runner), ``config`` and ``smsp_config`` (TOML files checked
against a schema), ``plots``, ``pareto_plots`` and ``axes`` (figures), ``reporting`` and
``console`` (atomic outputs, what the commands print).
"""
