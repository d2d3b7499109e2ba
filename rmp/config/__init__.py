"""RMPflow configuration files: leaf and resolver parameters in the Isaac Sim / Lula YAML layout.

Layer: may import no other package of the project; inside ``rmp`` its errors and file helpers, and the
leaves' and resolvers' parameter declarations (:mod:`rmp.leaves`, :mod:`rmp.resolvers`).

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
