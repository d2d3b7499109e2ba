"""Resolvers: policy centroids in joint space. ``RESOLVERS`` maps names to classes.

What lives here: the resolver contract (:mod:`rmp.resolvers.base`), the metric-weighted least squares
(:mod:`rmp.resolvers.deterministic`), the same inside joint limits (:mod:`rmp.resolvers.constrained`, a box
QP), the Wasserstein barycenter of stochastic leaves (:mod:`rmp.resolvers.wasserstein`) and its baseline of
one draw per leaf (:mod:`rmp.resolvers.sampled`).

Layer: may import no other package of the project; inside ``rmp`` the algebra, the errors, the kernels and
:mod:`rmp.centroids` (never the leaves or the flow: a resolver sees only what the flow hands it).
"""

from rmp.errors import InvalidGain
from rmp.resolvers.base import Problem, Resolver
from rmp.resolvers.constrained import Constrained, acceleration_bounds
from rmp.resolvers.deterministic import Deterministic
from rmp.resolvers.sampled import Sampled
from rmp.resolvers.wasserstein import Wasserstein

RESOLVERS: dict[str, type] = {
    "deterministic": Deterministic,
    "constrained": Constrained,
    "wasserstein": Wasserstein,
    "sampled": Sampled,
}


def make_resolver(name: str, **params) -> Resolver:
    """Create the resolver called ``name`` with ``params``.

    Raises:
        InvalidGain: for an unknown name (listing the valid ones) or an unknown parameter.

    """
    try:
        cls = RESOLVERS[name]
    except KeyError:
        raise InvalidGain(
            f"unknown resolver {name!r}; valid resolvers: {', '.join(sorted(RESOLVERS))}"
        ) from None
    try:
        return cls(**params)
    except TypeError as error:
        raise InvalidGain(f"resolver {name!r}: {error}") from None


__all__ = [
    "RESOLVERS",
    "Constrained",
    "Deterministic",
    "Problem",
    "Resolver",
    "Sampled",
    "Wasserstein",
    "acceleration_bounds",
    "make_resolver",
]
