"""Applying an RMPflow configuration file (:mod:`rmp.config`) to scenarios, and reading one for the CLI.

A configuration sets the scenario's ``[leaves.NAME]`` tables, its ``joint_limit_buffers`` and the resolver
parameters that the scenario's resolver accepts (``canonical_resolve``'s ``max_acceleration_norm`` is the
resolver's ``max_accel``). Values from the configuration replace the scenario's own, as ``--resolver``
replaces the scenario's resolver. The scenario that results is what runs and what a results table stores.
"""

from __future__ import annotations

import inspect
import sys

from scenarios.schema import Scenario


def resolver_params(config, resolver: str) -> dict:
    """The resolver parameters of ``config`` that resolver ``resolver`` takes (the rest do not apply)."""
    import rmp

    cls = rmp.RESOLVERS.get(resolver)
    if cls is None:
        return {}
    accepted = inspect.signature(cls).parameters
    return {k: v for k, v in config.resolver.items() if k in accepted}


def with_config(scenario: Scenario, config, resolver: str | None = None) -> Scenario:
    """``scenario`` with ``config``'s leaf, buffer and resolver parameters, run with ``resolver`` if given."""
    if config is None:
        return scenario if resolver is None else scenario.model_copy(update={"resolver": resolver})
    name = resolver or scenario.resolver
    leaves = {k: dict(v) for k, v in scenario.leaves.items()}
    for leaf, params in config.leaves.items():
        leaves[leaf] = {**leaves.get(leaf, {}), **params}
    update = {
        "resolver": name,
        "leaves": leaves,
        "resolver_params": {**scenario.resolver_params, **resolver_params(config, name)},
    }
    if config.joint_limit_buffers is not None:
        update["joint_limit_buffers"] = list(config.joint_limit_buffers)
    return Scenario.model_validate({**scenario.model_dump(), **update})


def read_config(path: str | None, robot=None):
    """Load the configuration at ``path`` for a command.

    Returns ``(config or None, problems)``; the problems are error lines (the command exits 2). The
    warning about Lula parameters that are not implemented is printed once on stderr.
    """
    if path is None:
        return None, []
    from rmp.config import ConfigError, load, unsupported_message

    try:
        config = load(path, warn=False)
    except ConfigError as error:
        return None, [str(error)]
    if config.unsupported:
        print(f"warning: {unsupported_message(config)}", file=sys.stderr)
    if robot is not None and config.joint_limit_buffers is not None:
        if len(config.joint_limit_buffers) != robot.nq:
            return None, [
                f"{path}: joint_limit_buffers: expected {robot.nq} values for {robot.name}, "
                f"one per joint (got {len(config.joint_limit_buffers)})"
            ]
    return config, []
