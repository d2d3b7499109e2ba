"""The exact barycenter of two stochastic leaves: one assignment on the pairwise least-squares residuals.

With two stochastic leaves ``i, j`` (any Dirac leaves and ridge besides) every support point ``x_k`` takes,
under an optimal plan, one sample ``a`` of leaf ``i`` and one sample ``b`` of leaf ``j`` (when ``K_i`` and
``K_j`` divide ``K``, plans may be taken with whole samples: Birkhoff on the replicated problem). For a fixed
pair ``(a, b)`` the best support point is the deterministic resolve of the tuple (the Diracs, ``y_ia``,
``y_jb``), a weighted least-squares solve, and its residual is

    r(a, b) = r_0 + alpha_a + beta_b - 2 g_ia^T A g_jb,

with ``A = sum_l w_l J_l^T M_l J_l + ridge I`` and ``g_ia = A^-1 w_i J_i^T M_i y_ia`` the resolve term of
sample ``a`` (the cross term of the two blocks' residuals: the stacked whitened targets of different leaves
are orthogonal, so only ``g^T A g`` remains). So ``F = (1/K) sum_k r(a_k, b_k)`` over balanced pairings
``k -> (a_k, b_k)``; each sample ``a`` is used ``K/K_i`` times and each ``b`` ``K/K_j`` times, so
``alpha`` and ``beta`` add the same constant to every pairing and the optimum is the assignment of the
``K x K`` costs ``C_kl = -g_i,k mod K_i^T A g_j,l mod K_j`` (support point ``k`` takes sample
``k mod K_i`` of leaf ``i`` and ``sigma(k) mod K_j`` of leaf ``j``). The global optimum of the
free-support problem is therefore found by one exact assignment, in ``O(K^2 n + K^3)``.

With three or more stochastic leaves the same pairing of two of them, the others held at their sample means
(Diracs), gives starting supports for the block-coordinate descent.
"""

from __future__ import annotations

import numpy as np

from rmp.centroids.problem import Problem
from rmp.centroids.transport import assign


def pairable(problem: Problem, i: int, j: int) -> bool:
    """Whether stochastic leaves ``i`` and ``j`` have sizes dividing ``K``."""
    K = problem.K
    return K % problem.stochastic[i].Ki == 0 and K % problem.stochastic[j].Ki == 0


def best_pairing(problem: Problem, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Optimal pairing of the samples of stochastic leaves ``i`` and ``j`` (see the module docstring).

    Args:
        problem: A prepared problem with at least two stochastic leaves.
        i: Position of the first leaf in ``problem.stochastic``.
        j: Position of the second leaf; both sizes must divide ``problem.K`` (:func:`pairable`).

    Returns:
        ``(s_i, s_j)``, ``int`` arrays ``(K,)``: support point ``k`` takes sample ``s_i[k]`` of leaf ``i`` and
        ``s_j[k]`` of leaf ``j``.

    """
    K = problem.K
    first, second = problem.stochastic[i], problem.stochastic[j]
    # C_ab = -g_ia^T (A g_jb), A g_jb = JR_j (sqrt(w_j) R_j y_jb): two thin products, no n x n matrix
    C = -(first.YG @ problem.JR[:, second.cols]) @ second.YR.T  # (K_i, K_j)
    if first.Ki == K and second.Ki == K:
        return np.arange(K), assign(C)[0]
    rows, cols = np.arange(K) % first.Ki, np.arange(K) % second.Ki
    sigma = assign(np.ascontiguousarray(C[rows][:, cols]))[0]
    return rows, cols[sigma]


def pairwise_support(problem: Problem, i: int, j: int) -> tuple[np.ndarray, list]:
    """The support of :func:`best_pairing` of leaves ``i, j``, the other stochastic leaves at their means.

    Returns:
        ``(X, plans)``: the support ``(K, n)`` and, for each stochastic leaf, the plan ``(s, None)`` of the
        pairing (``None`` for the leaves held at their means, whose plans the descent computes).

    """
    s_i, s_j = best_pairing(problem, i, j)
    X = problem.x0 + problem.stochastic[i].YG[s_i] + problem.stochastic[j].YG[s_j]
    plans: list = []
    for position, leaf in enumerate(problem.stochastic):
        if position == i:
            plans.append((s_i, None))
        elif position == j:
            plans.append((s_j, None))
        else:
            X = X + leaf.YG.mean(axis=0)
            plans.append(None)
    return X, plans
