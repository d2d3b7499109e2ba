"""Compiled inner loops (numba) behind the public numpy API.

A control step touches tiny arrays (7 joints, tens of points, hundreds of pairs), where each numpy call costs
about a microsecond of overhead. The loops that run every step are therefore compiled once with numba and
called with whole stacks at a time. The shared ones live here:

- :mod:`rmp.kernels.jit`: the compilation settings (``njit``, ``inline``) and the on-disk cache, keyed on the
  package's sources;
- :mod:`rmp.kernels.points`: joint placements (forward kinematics) and point Jacobians, velocities and
  curvatures from the WORLD joint Jacobian and its time derivative;
- :mod:`rmp.kernels.pullback`: pullbacks of stacked task RMPs accumulated into the root RMP;
- :mod:`rmp.kernels.solve`: the scaled, ridge-regularized Cholesky resolve;
- :mod:`rmp.kernels.fused`: the built-in leaves of a flow as one program (:mod:`rmp.fused`), and whole
  batched steps (:mod:`rmp.batch`);
- :mod:`rmp.kernels.reference`: the arithmetic of a :class:`rmp.Controller` tick (the reference state, its
  ring of past values, the blend of a measurement, the command).

Kernels that belong to one idea sit beside it: each built-in leaf's policy in its leaf module, each map's
state in its map module, the primitive distances in :mod:`rmp.geometry.distance`, the exact assignment in
:mod:`rmp.centroids.assignment`. Each kernel is the only implementation of its formula; the docstrings of
the modules that call them state the math. Returning an array from a kernel costs about 0.35 us, so maps
with fixed-size outputs write into buffers they own (see :class:`rmp.maps.base.TaskState`).

Layer: may import no other package of the project, and nothing of ``rmp`` outside this package: every
other part of ``rmp`` may call a kernel, a kernel calls no other part of ``rmp``.
"""
