"""Policy centroids.

The Wasserstein barycenter behind the stochastic resolver, and the paper's other instances:

- :func:`wasserstein_barycenter`: free-support barycenter of pulled-back sample distributions
  (:mod:`rmp.centroids.wasserstein`; its inputs, precomputed problem, exact transport, compiled assignment
  and exact two-leaf solution each in a module of their own);
- :func:`utility_centroid`, :func:`utility_scores`: centroids of discrete-action value functions, and
  :mod:`rmp.centroids.mdp` with the paper's decision problems;
- :func:`power_mean`: generalized means of experts (sum of experts ``b = 1``, product ``b -> 0``);
- :func:`median_bandwidth`, :func:`mmd2`, :func:`kernel_herding`: MMD centroids of implicit policies.

Layer: may import no other package of the project; inside ``rmp`` only its errors and kernels (the
centroids are plain functions of arrays: no robot, flow or leaf).
"""

from rmp.centroids.means import power_mean
from rmp.centroids.mmd import kernel_herding, median_bandwidth, mmd2
from rmp.centroids.utility import utility_centroid, utility_scores
from rmp.centroids.wasserstein import BarycenterInfo, wasserstein_barycenter

__all__ = [
    "BarycenterInfo",
    "kernel_herding",
    "median_bandwidth",
    "mmd2",
    "power_mean",
    "utility_centroid",
    "utility_scores",
    "wasserstein_barycenter",
]
