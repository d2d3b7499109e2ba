"""The control loop a robot driver calls: measured joint state in, position/velocity/acceleration targets out.

:class:`Controller` wraps a :class:`rmp.Flow` and keeps its own *reference* state ``(q_r, v_r)`` at the time
``t_r`` of the last tick, with the acceleration ``a_r`` it commanded then. One call
``cmd = controller.update(q_m, v_m, t)`` does:

1. **Check the sample.** ``q_m`` (nq,) and ``v_m`` (nv,) must be finite and of the right shape, ``t`` (the
   time the sample was taken) finite. If not: an ``"invalid"`` braking command (below). The controller's
   clock is ``now`` when the driver passes it, else ``max(t_r + dt, t)`` (one period per call). The sample's
   age is ``now - t_s`` with ``t_s`` the newest sample time seen; a sample whose ``t`` does not advance
   carries no news, and once the age exceeds ``max_age_s`` the command is a ``"stale"`` brake.
2. **Integrate the reference** from ``t_r`` to ``now`` with the acceleration it commanded, semi-implicit Euler
   (the integrator of :mod:`scenarios.sim`)::

       h = min(now - t_r, max_step_s),   v_r <- v_r + h a_r,   q_r <- q_r + h v_r.

   A late tick integrates over the real elapsed time, capped at ``max_step_s`` (default ``4 dt``).
3. **Blend in the measurement** (only a fresh, valid one). The controller keeps the reference of the last
   ``max_age_s`` (one row per tick), compares the sample with the reference *at the sample's time* ``t``,
   and moves the current reference (and its stored past, so that no innovation is counted twice) by a
   share ``beta`` of the difference, a first-order filter of time constant ``blend_s``::

       e = x_m - x_r(t),   beta = 1 - exp(-h / blend_s),   x_r <- x_r + beta e   for x = q, v.

   No drift: a gap between robot and reference shrinks by ``1 - beta`` per tick, so the reference can never
   wander away from the robot. No jump: the reference moves by at most ``beta |e|`` per tick. Delay-free
   comparison: a late sample (latency) is compared with where the reference was when it was taken, so a
   constant latency causes no bias; an exact torque realization gives ``e = 0`` (the robot *is* the
   reference) and noise is low-pass filtered. ``blend_s = 0`` (``beta = 1``) adopts the measurement.
4. **Step the flow** at the reference, ``a = flow.step(q_r, v_r)``, and command the next tick's targets::

       v_cmd = v_r + dt a,   q_cmd = q_r + dt v_cmd,   qdd_cmd = a.

   What is handed to the drive is clipped to the limits: ``q_cmd`` into ``[q_min, q_max]``, ``v_cmd`` into
   ``[-v_max, v_max]`` (a no-op while the flow's joint-limit and velocity-cap leaves do their job).

**Braking.** A fault (an invalid or stale sample, or a flow that raises an :class:`rmp.errors.RmpError`)
stops the reference along its current direction of motion, every joint within its acceleration limit::

    T = max_i |v_i| / a_max_i,   a = -v / max(T, dt),   v <- v + dt a,   q <- q + dt v,

so all joints stop together after ``T`` (the path is kept to first order) and ``|a_i| <= a_max_i``. The
position stays inside the joint limits: a joint whose next position would leave them is stopped at the
limit. The status is ``"invalid"`` or ``"stale"`` while the fault lasts and ``"braking"`` once fresh valid
samples are back but the reference is not yet at rest; at rest, normal control (``"ok"``) resumes.

``update`` never raises in the loop; :meth:`Controller.reset` starts over from a configuration at rest.
Until the first ``reset(q)`` or valid sample the reference is the robot's home configuration at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from rmp.errors import InvalidGain, NonFiniteError, RmpError, ShapeError
from rmp.kernels import reference

Status = Literal["ok", "stale", "invalid", "braking"]
STATUSES: tuple[str, ...] = ("ok", "stale", "invalid", "braking")


@dataclass(frozen=True)
class Command:
    """The targets of one tick, for the time ``t`` [s] of the next tick.

    Attributes:
        q: position target (nq,) [rad], inside the joint limits.
        v: velocity target (nv,) [rad/s], within the velocity limits.
        qdd: acceleration (nv,) [rad/s^2] that leads to them (the flow's, or the brake's).
        status: ``"ok"``, ``"stale"``, ``"invalid"`` or ``"braking"`` (module docstring).
        t: time the targets are for [s].

    """

    q: np.ndarray
    v: np.ndarray
    qdd: np.ndarray
    status: Status
    t: float


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidGain(f"Controller {name} must be a finite time {bound} [s], got {value}")
    return value


class Controller:
    """Turn a flow's accelerations into safe position/velocity targets for a driver (module docstring).

    Args:
        flow: the :class:`rmp.Flow` (its robot gives the limits ``q_min, q_max, v_max, a_max``).
        dt: control period [s].
        max_age_s: a sample older than this [s] brakes the arm (``"stale"``).
        blend_s: time constant [s] of blending the measurement into the reference (0: use it as is).
        max_step_s: longest interval [s] one tick integrates over (default ``4 dt``).

    Attributes:
        last: the last command (``None`` before the first tick).
        error: the first flow error since the last reset (``"Type: message"``), ``None`` if none.

    Raises:
        rmp.errors.InvalidGain: for a period or time that is not finite and positive (``blend_s`` may be 0),
            or ``max_step_s < dt``.

    """

    def __init__(
        self,
        flow,
        dt: float,
        *,
        max_age_s: float = 0.05,
        blend_s: float = 0.05,
        max_step_s: float | None = None,
    ):
        self.flow = flow
        self.robot = flow.robot
        self.dt = _positive("dt", dt)
        self.max_age_s = _positive("max_age_s", max_age_s)
        self.blend_s = _positive("blend_s", blend_s, allow_zero=True)
        self.max_step_s = _positive("max_step_s", 4.0 * self.dt if max_step_s is None else max_step_s)
        if self.max_step_s < self.dt:
            raise InvalidGain(f"Controller max_step_s ({self.max_step_s}) must be >= dt ({self.dt})")
        robot = self.robot
        self._q_min, self._q_max = np.asarray(robot.q_min, float), np.asarray(robot.q_max, float)
        self._v_max, self._a_max = np.asarray(robot.v_max, float), np.asarray(robot.a_max, float)
        self._v_low = -self._v_max
        self._shapes = ((robot.nq,), (robot.nv,))
        self.reset()

    # ------------------------------------------------------------------ state

    def reset(self, q=None) -> None:
        """Start over at rest at ``q`` [rad] (the next valid sample sets the reference if ``q`` is None).

        Raises:
            rmp.errors.ShapeError: if ``q`` is not ``(nq,)``.
            rmp.errors.NonFiniteError: if ``q`` is not finite.

        """
        robot = self.robot
        if q is None:
            self._q = np.clip(np.asarray(robot.home, float), self._q_min, self._q_max)
            self._synced = False
        else:
            q = np.asarray(q, dtype=float)
            if q.shape != (robot.nq,):
                raise ShapeError("q", (robot.nq,), q.shape)
            if not np.all(np.isfinite(q)):
                raise NonFiniteError(f"q must be finite, got {q}")
            self._q = q.copy()
            self._synced = True
        self._v = np.zeros(robot.nv)
        self._a = np.zeros(robot.nv)
        self._t: float | None = None  # time of the reference
        self._t_sample: float | None = None  # time of the newest sample seen
        rows = int(math.ceil(self.max_age_s / self.dt)) + 2
        self._past_t = np.zeros(rows)
        self._past_q = np.zeros((rows, robot.nq))
        self._past_v = np.zeros((rows, robot.nv))
        self._count = 0
        self._ordered = True
        self._braking = False
        self.last: Command | None = None
        self.error: str | None = None

    @property
    def reference(self) -> tuple[np.ndarray, np.ndarray]:
        """The reference state ``(q_r, v_r)`` at the last tick (copies)."""
        return self._q.copy(), self._v.copy()

    # ------------------------------------------------------------------ the tick

    def update(self, q_measured, v_measured, t: float, now: float | None = None) -> Command:
        """One tick at the sample ``(q_measured, v_measured)`` taken at ``t`` [s]; never raises.

        Args:
            q_measured: measured joint positions (nq,) [rad].
            v_measured: measured joint velocities (nv,) [rad/s].
            t: time the sample was taken [s].
            now: the driver's clock at this tick [s], if it has one (module docstring, step 1).

        """
        q_m, v_m, t_m = self._sample(q_measured, v_measured, t)
        now = self._clock(t_m, now)
        if self._usual(t_m, now):
            return self._advance(q_m, v_m, t_m, now)
        h = self._integrate(now)
        self._remember(now)
        if t_m is None:
            return self._brake("invalid", now)
        fresh = self._t_sample is None or t_m > self._t_sample
        if fresh:
            self._t_sample = t_m
        if now - self._t_sample > self.max_age_s:
            return self._brake("stale", now)
        if fresh:
            if not self._synced:
                self._q[:], self._v[:] = q_m, v_m
                self._count = 0
                self._remember(now)
                self._synced = True
            else:
                self._blend(q_m, v_m, t_m, h)
        if self._braking:
            return self._brake("braking", now)
        return self._resolve(now)

    def _resolve(self, now: float) -> Command:
        """Step the flow at the reference and hand out the command (brake if the flow raises)."""
        try:
            a = self.flow.step(self._q, self._v)
        except RmpError as failure:
            if self.error is None:
                self.error = f"{type(failure).__name__}: {failure}"
            return self._brake("invalid", now)
        return self._command(a, now, "ok")

    def _usual(self, t_m: float | None, now: float) -> bool:
        """Whether this tick is the usual one: a fresh, recent sample for a synced, running reference."""
        return (
            t_m is not None
            and self._t is not None
            and self._synced
            and not self._braking
            and (self._t_sample is None or t_m > self._t_sample)
            and now - t_m <= self.max_age_s
        )

    def _advance(self, q_m: np.ndarray, v_m: np.ndarray, t_m: float, now: float) -> Command:
        """The usual tick in one compiled call: the same steps, in the same order, as the general path."""
        h = min(max(now - self._t, 0.0), self.max_step_s)
        self._count, ordered = reference.advance(
            now, h, self._q, self._v, self._a, self._past_t, self._past_q, self._past_v, self._count,
            int(self._ordered), q_m, v_m, t_m + 1e-9 * self.dt, self._beta(h),
        )  # fmt: skip
        self._t, self._t_sample, self._ordered = now, t_m, bool(ordered)
        return self._resolve(now)

    def _sample(self, q, v, t):
        """The sample as float arrays and time, or ``(None, None, None)`` if it is malformed."""
        try:
            q = np.asarray(q, dtype=float)
            v = np.asarray(v, dtype=float)
            t = float(t)
        except (TypeError, ValueError):
            return None, None, None
        if (q.shape, v.shape) != self._shapes or not math.isfinite(t):
            return None, None, None
        if not (math.isfinite(float(q @ q)) and math.isfinite(float(v @ v))):
            return None, None, None
        return q, v, t

    def _clock(self, t: float | None, now) -> float:
        """Return the tick time: the driver's ``now``, else one period after the last tick or the sample's."""
        if now is not None:
            try:
                now = float(now)
            except (TypeError, ValueError):
                now = None
            if now is not None and not math.isfinite(now):
                now = None
        last = self._t
        if now is None:
            now = (last + self.dt if last is not None else 0.0) if t is None else t
            if last is not None:
                now = max(now, last + self.dt)
        elif t is not None:
            now = max(now, t)  # a sample cannot come from the future
        return now

    def _integrate(self, now: float) -> float:
        """Integrate the reference from its time to ``now`` (capped); return the step ``h`` [s]."""
        if self._t is None:
            self._t = now
            return 0.0
        h = min(max(now - self._t, 0.0), self.max_step_s)
        reference.integrate(self._q, self._v, self._a, h)
        self._t = now
        return h

    def _remember(self, now: float) -> None:
        """Store the reference at ``now`` in the ring of the last ``max_age_s``."""
        self._count, ordered = reference.remember(
            now, self._q, self._v, self._past_t, self._past_q, self._past_v, self._count, int(self._ordered)
        )
        self._ordered = bool(ordered)  # False after a clock that went back: _past searches every row

    def _past(self, t: float) -> int | None:
        """Row of the stored reference at the latest tick not after ``t``, or ``None``.

        Of rows stored at the same time, the one with the lowest index. While the rows are in time order
        (the clock never went back) the walk goes back from the newest row.
        """
        row = reference.past_row(self._past_t, self._count, self._ordered, t + 1e-9 * self.dt)
        return None if row < 0 else row

    def _blend(self, q_m: np.ndarray, v_m: np.ndarray, t: float, h: float) -> None:
        row = reference.past_row(self._past_t, self._count, self._ordered, t + 1e-9 * self.dt)
        beta = self._beta(h)
        if beta > 0.0:
            reference.blend(self._q, self._v, q_m, v_m, row, beta, self._past_q, self._past_v, self._count)

    def _beta(self, h: float) -> float:
        """The share of the gap to the measurement a blend over ``h`` [s] closes."""
        if self.blend_s == 0.0:
            return 1.0
        return 1.0 - math.exp(-h / self.blend_s) if h > 0.0 else 0.0

    def _command(self, a: np.ndarray, now: float, status: Status) -> Command:
        """Store ``a`` as the reference's acceleration and hand out the next tick's (clipped) targets."""
        self._a, qdd, q, v = reference.command(
            self._q, self._v, np.asarray(a, dtype=float), self.dt, self._q_min, self._q_max, self._v_low,
            self._v_max,
        )  # fmt: skip
        command = Command(q, v, qdd, status, now + self.dt)  # positional: a third cheaper every tick
        self.last = command
        return command

    def _brake(self, status: Status, now: float) -> Command:
        """Stop the reference along its direction of motion within ``a_max`` and the joint limits."""
        self._braking = True
        dt = self.dt
        v = self._v
        stop_s = float(np.max(np.abs(v) / self._a_max)) if v.size else 0.0
        a = -v / max(stop_s, dt)
        v_next = v + dt * a
        if stop_s <= dt:
            v_next[:] = 0.0
        q_next = self._q + dt * v_next
        outside = (q_next < self._q_min) | (q_next > self._q_max)
        if outside.any():  # a joint that would leave its limits lands on the limit instead
            q_next = np.clip(q_next, self._q_min, self._q_max)
            v_next[outside] = (q_next[outside] - self._q[outside]) / dt
        a = (v_next - v) / dt
        self._a = a  # the reference stays at (q_r, v_r) at ``now``: the next tick integrates the brake
        if status == "braking" and not v_next.any():
            self._braking = False
        command = Command(q=q_next.copy(), v=v_next.copy(), qdd=a.copy(), status=status, t=now + dt)
        self.last = command
        return command
