"""Reach/avoid scenarios: TOML files, their schema, the MuJoCo simulation loop, metrics, suites, the CLI.

What lives here: the scenario file format (:mod:`scenarios.schema`, its models in :mod:`scenarios.models`
and :mod:`scenarios.schema_world`), the checks that need the robot (:mod:`scenarios.validate`), building the
flow and world (:mod:`scenarios.build`), the MuJoCo loop and its metrics (:mod:`scenarios.sim`,
:mod:`scenarios.runner`), seeded suites (:mod:`scenarios.suite`, :mod:`scenarios.traps`,
:mod:`scenarios.clutter`, registered in :mod:`scenarios.generators`), sweeps and result tables, the paper's
figures (:mod:`scenarios.figures`), gain tuning (:mod:`scenarios.tune`) and the ``rmp`` command line
(:mod:`scenarios.commands`).

Layer: may import ``rmp``, ``robots`` and ``viz``; it is the top: nothing of the project imports it.

>>> from scenarios.schema import load_scenario
>>> from scenarios.runner import run_scenario
>>> result = run_scenario(load_scenario("free_reach"))     # doctest: +SKIP
>>> result.metrics["success"]                              # doctest: +SKIP
True
"""
