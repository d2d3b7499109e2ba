"""The ``rmp`` command line, one module per subcommand.

Each module exposes ``register(subparsers)``, which adds its parser and sets ``func(args) -> int`` (the exit
status); :mod:`scenarios.cli` assembles them (``rmp list``, ``run``, ``check``, ``figure``, ``robot``,
``config``, ``tune``, ``bench step``, ``bench suite``).

Layer: may import ``rmp``, ``robots``, ``viz`` and the rest of ``scenarios``; nothing imports a command
module but the command line.
"""
