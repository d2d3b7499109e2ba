"""Compiled inner loops (numba) behind the public numpy API.

A control step touches tiny arrays (7 joints, tens of points, hundreds of pairs), where each numpy call costs
about a microsecond of overhead. The loops that run every step are therefore compiled once with numba
(``cache=True``: the machine code is kept next to the sources) and called with whole stacks at a time:

- :mod:`rmp.kernels.points`: joint placements (forward kinematics) and point Jacobians, velocities and
  curvatures from the WORLD joint Jacobian and its time derivative;
- :mod:`rmp.kernels.pullback`: pullbacks of stacked task RMPs accumulated into the root RMP;
- :mod:`rmp.kernels.solve`: the scaled, ridge-regularized Cholesky resolve.

Each kernel is the only implementation of its formula; the modules that call them document the math.
"""
