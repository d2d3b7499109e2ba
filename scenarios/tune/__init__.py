"""Gain tuning: an Optuna study over the leaves' declared search spaces, scored on a seeded suite.

- :mod:`scenarios.tune.space`: which parameters vary (each leaf's ``search_space``) and the configuration a
  set of values makes;
- :mod:`scenarios.tune.score`: evaluating a configuration on a suite and the lexicographic loss;
- :mod:`scenarios.tune.study`: the stored, resumable study;
- :mod:`scenarios.tune.plot`: optimisation history and parameter importances.

Layer: may import ``rmp`` (its configuration files and leaves) and the rest of ``scenarios`` (suites and
sweeps).
"""
