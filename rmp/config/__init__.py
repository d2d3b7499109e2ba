"""RMPflow configuration files: leaf and resolver parameters in the Isaac Sim / Lula YAML layout.

>>> from rmp import config
>>> text = config.dumps(config.defaults())
>>> config.loads(text).same_parameters(config.defaults())
True
"""

from rmp.config.io import (
    ConfigError,
    RmpConfig,
    UnsupportedParameters,
    defaults,
    dump,
    dumps,
    load,
    loads,
    unsupported_message,
)

__all__ = [
    "ConfigError",
    "RmpConfig",
    "UnsupportedParameters",
    "defaults",
    "dump",
    "dumps",
    "load",
    "loads",
    "unsupported_message",
]
