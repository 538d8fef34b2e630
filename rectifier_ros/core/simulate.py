# Copyright 2026 The rectifier_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

r"""
Time integration of plants (:mod:`rectifier_ros.core.plant`).

Two input modes, as in (2.3)/(2.6):

* ``'torque'``: the input :math:`u(t)` drives the full state
  ``x = [theta, theta_dot, w, v]`` (first and second equation);
* ``'shape'``: :math:`\theta(t)` is prescribed and only ``[w, v]`` is
  integrated through the second equation, as the reference does when it
  imposes an observed motion (section 4.2.1).

:class:`PlantStepper` is a fixed-step classic Runge-Kutta (RK4) integrator
for real-time use (the plant node); :func:`simulate` drives a plant with a
:class:`~rectifier_ros.core.gait.Gait` for whole periods, by RK4 or by
:func:`scipy.integrate.solve_ivp`, and returns a :class:`SimulationResult`
whose average velocity over whole periods is the quantity (4.10) predicts.
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.integrate import solve_ivp

from .errors import InvalidArgumentError
from .plant import as_f64

MODES = ('torque', 'shape')
#: Methods of :func:`simulate`: fixed-step ``'rk4'`` or a solve_ivp method.
METHODS = ('rk4', 'RK45', 'RK23', 'DOP853', 'Radau', 'BDF', 'LSODA')


class SimulationDivergedError(FloatingPointError):
    """
    The integrated state became non-finite (NaN or Inf).

    The integrator keeps the last finite state; a smaller step (see
    :func:`rk4_step_limit`) or a smaller input usually cures it.
    """


# -- input checks (scipy.integrate style: short, naming the argument) -----------
def _check_vector(value, name, size):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f'`{name}` must be a real numeric array') from None
    if arr.shape != (size,):
        raise InvalidArgumentError(f'`{name}` must have shape ({size},), got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(f'`{name}` must be finite')
    return arr


def _check_step(dt, name='dt'):
    try:
        h = float(dt)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f'`{name}` must be a real number, got {dt!r}') from None
    if not math.isfinite(h) or h <= 0:
        raise InvalidArgumentError(f'`{name}` must be positive and finite, got {h}')
    return h


def _check_mode(mode):
    if mode not in MODES:
        raise InvalidArgumentError(f"`mode` must be 'torque' or 'shape', got {mode!r}")
    return mode


def _check_count(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(f'`{name}` must be an integer, got {value!r}')
    if value < minimum:
        raise InvalidArgumentError(f'`{name}` must be >= {minimum}, got {value}')
    return int(value)


def _diverged(t, where):
    return SimulationDivergedError(
        f'state became non-finite at t = {t:.6g} s ({where}): the step is beyond the '
        'stability limit of the plant (see rk4_step_limit) or the input is too large')


# -- classic RK4 steps --------------------------------------------------------
def _rk4_torque(f, t, x, h, ua, ub, uc):
    """One RK4 step of ``x' = f(t, x, u)`` with ``u`` given at t, t+h/2, t+h."""
    k1 = f(t, x, ua)
    k2 = f(t + 0.5 * h, x + (0.5 * h) * k1, ub)
    k3 = f(t + 0.5 * h, x + (0.5 * h) * k2, ub)
    k4 = f(t + h, x + h * k3, uc)
    return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def _rk4_feedback(f, control, t, x, h):
    """One RK4 step with ``u = control(t, x)`` evaluated at every stage."""
    ua = control(t, x)
    k1 = f(t, x, ua)
    tm = t + 0.5 * h
    xb = x + (0.5 * h) * k1
    k2 = f(tm, xb, control(tm, xb))
    xc = x + (0.5 * h) * k2
    k3 = f(tm, xc, control(tm, xc))
    xd = x + h * k3
    uc = control(t + h, xd)
    k4 = f(t + h, xd, uc)
    return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4), uc


def _rk4_shape(f, t, y, h, sa, sb, sc):
    """One RK4 step of ``y' = f(t, y, theta, theta_dot)``; ``s* = (theta, theta_dot)``."""
    k1 = f(t, y, *sa)
    k2 = f(t + 0.5 * h, y + (0.5 * h) * k1, *sb)
    k3 = f(t + 0.5 * h, y + (0.5 * h) * k2, *sb)
    k4 = f(t + h, y + h * k3, *sc)
    return y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


class PlantStepper:
    """
    Fixed-step classic RK4 integrator of a :class:`~rectifier_ros.core.plant.Plant`.

    Parameters
    ----------
    plant : Plant
        The plant; its state is ``x = [theta (n), theta_dot (n), w (p), v (p)]``.
    dt : float
        Step size in s (> 0).  Explicit RK4 is stable only for
        ``dt <= rk4_step_limit(plant, mode)``; a step that produces a
        non-finite state raises :class:`SimulationDivergedError` and leaves
        the state at its last finite value.
    mode : {'torque', 'shape'}
        ``'torque'`` integrates (2.3)/(2.6) under an input ``u``;
        ``'shape'`` takes a prescribed ``theta(t)`` and integrates ``w, v``.
    x0 : (2n + 2p,) array_like, optional
        Initial state; default the nominal posture at rest.
    compiled : bool or str
        Torque mode: use the plant's compiled fused RK4 steps
        (:meth:`~rectifier_ros.core.plant.Plant.torque_kernel`) when it has
        them -- held inputs, inputs ``u(t)`` and a :class:`JointServo` then
        run without a Python call per stage; other ``control`` callables, and
        plants without a kernel, use :meth:`Plant.rhs_torque` in Python.  The
        kernel is compiled (or loaded from cache) here, not at the first step.
        A string picks the backend (``'c'``, ``'numba'``, ``'auto'``; see
        :mod:`rectifier_ros.core.jit`); True uses the ``RECTIFIER_KERNEL`` choice.

    """

    def __init__(self, plant, dt, mode='torque', x0=None, compiled=True):
        self.plant = plant
        self.dt = _check_step(dt)
        self.mode = _check_mode(mode)
        self._n, self._p, self._l = int(plant.n), int(plant.p), int(plant.n_actuators)
        self._size = 2 * self._n + 2 * self._p
        self._f_torque = plant.rhs_torque
        self._f_shape = plant.rhs_shape
        get_kernel = getattr(plant, 'torque_kernel', None)
        self._kernel = None
        if compiled and self.mode == 'torque' and callable(get_kernel):
            self._kernel = get_kernel() if compiled is True else get_kernel(compiled)
        self.reset(x0)

    @property
    def compiled(self):
        """Return whether torque-mode steps run in the plant's compiled kernel."""
        return self._kernel is not None

    @property
    def backend(self):
        """Return the compiled backend of the steps (``'c'``, ``'numba'``) or ``'numpy'``."""
        return 'numpy' if self._kernel is None else self._kernel.backend

    # -- state ------------------------------------------------------------------
    def reset(self, x0=None, t0=0.0):
        """Reset time to ``t0`` and the state to ``x0`` (default: nominal posture at rest)."""
        x = (self.plant.initial_state() if x0 is None
             else _check_vector(x0, 'x0', self._size))
        t0 = float(t0)
        if not math.isfinite(t0):
            raise InvalidArgumentError('`t0` must be finite')
        self._x = np.array(x, dtype=float)
        self._t0 = t0
        self._k = 0
        self._u = np.zeros(self._l)

    @property
    def t(self):
        """Return the current time in s (``t0 + steps * dt``, no accumulated rounding)."""
        return self._t0 + self._k * self.dt

    @property
    def steps(self):
        """Return the number of steps taken since the last reset."""
        return self._k

    @property
    def x(self):
        """Copy of the state ``[theta, theta_dot, w, v]``."""
        return self._x.copy()

    @property
    def theta(self):
        """Shape and orientation variables (n,), nominal posture included."""
        return self._x[:self._n].copy()

    @property
    def theta_dot(self):
        """Shape velocity (n,)."""
        return self._x[self._n:2 * self._n].copy()

    @property
    def w(self):
        """Centre-of-mass position (p,)."""
        return self._x[2 * self._n:2 * self._n + self._p].copy()

    @property
    def v(self):
        """Centre-of-mass velocity (p,)."""
        return self._x[2 * self._n + self._p:].copy()

    @property
    def u(self):
        """Input applied at the end of the last torque-mode step (l,)."""
        return self._u.copy()

    # -- stepping -----------------------------------------------------------------
    def step(self, u=None, theta=None, theta_dot=None, n=1, control=None):
        """
        Advance ``n`` steps and return the new state (a copy).

        Torque mode: ``u`` is ``None`` (zero input), an (l,) array held over
        the ``n`` steps, or a callable ``u(t)`` evaluated at the RK4 stages;
        alternatively ``control(t, x) -> u`` is state feedback evaluated at
        every stage (e.g. a joint servo).

        Shape mode: ``theta`` and ``theta_dot`` are callables of ``t``
        (evaluated at the stages) or (n,) values; values are held at
        constant velocity over the ``n`` steps, ``theta(t) = theta +
        (t - t_start) theta_dot`` (``theta_dot`` defaults to zero).

        Raises :class:`SimulationDivergedError` if the state becomes
        non-finite; the state then stays at the last finite step.
        """
        n = _check_count(n, 'n', 0)
        if self.mode == 'torque':
            if theta is not None or theta_dot is not None:
                raise InvalidArgumentError('`theta`/`theta_dot` are inputs of shape mode only')
            if self._kernel is None or not self._step_compiled(u, control, n):
                # Overflow on the way to a non-finite state is reported by _accept instead.
                with np.errstate(over='ignore', invalid='ignore'):
                    self._step_torque(u, control, n)
        else:
            if u is not None or control is not None:
                raise InvalidArgumentError('`u`/`control` are inputs of torque mode only')
            with np.errstate(over='ignore', invalid='ignore'):
                self._step_shape(theta, theta_dot, n)
        return self._x.copy()

    def _step_compiled(self, u, control, n):
        """Torque-mode steps in the plant's kernel; False if the input needs Python stages."""
        if control is not None:
            if u is not None:
                raise InvalidArgumentError('give either `u` or `control`, not both')
            affine = getattr(control, 'affine', None)
            if not callable(affine):
                return False
            U, G = affine(self._stage_times(max(n, 1)), self._size)
            U = as_f64(U)
            if U.shape != (2 * max(n, 1) + 1, self._l) or not np.isfinite(U).all():
                raise InvalidArgumentError(
                    f'`control.affine` must give finite inputs of shape ({2 * max(n, 1) + 1}, '
                    f'{self._l}), got {U.shape}')
            self._kernel_run(U, G, n)
        elif callable(u):
            _check_vector(u(self.t), 'u(t)', self._l)
            times = self._stage_times(n)
            U = np.empty((times.size, self._l))
            for i, t in enumerate(times):
                U[i] = u(t)
            self._kernel_run(U, None, n)
        else:
            uu = np.zeros(self._l) if u is None else _check_vector(u, 'u', self._l)
            self._kernel_run(as_f64(uu.reshape(1, self._l)), None, n)
            self._u = uu.copy()
        return True

    def _step_torque(self, u, control, n):
        f, h, x = self._f_torque, self.dt, self._x
        if control is not None:
            if u is not None:
                raise InvalidArgumentError('give either `u` or `control`, not both')
            if not callable(control):
                raise InvalidArgumentError('`control` must be callable as control(t, x)')
            _check_vector(control(self.t, x), 'control(t, x)', self._l)
            for _ in range(n):
                t = self.t
                xn, uc = _rk4_feedback(f, control, t, x, h)
                x = self._accept(xn, t + h)
                self._u = uc
            return
        if callable(u):
            _check_vector(u(self.t), 'u(t)', self._l)
            for _ in range(n):
                t = self.t
                ua, ub, uc = u(t), u(t + 0.5 * h), u(t + h)
                x = self._accept(_rk4_torque(f, t, x, h, ua, ub, uc), t + h)
                self._u = np.asarray(uc, dtype=float)
            return
        uu = np.zeros(self._l) if u is None else _check_vector(u, 'u', self._l)
        for _ in range(n):
            t = self.t
            x = self._accept(_rk4_torque(f, t, x, h, uu, uu, uu), t + h)
        self._u = uu.copy()

    def _stage_times(self, n):
        """Return the RK4 stage times of the next ``n`` steps: t, t + h/2, ..., t + n h."""
        return self._t0 + (self._k + 0.5 * np.arange(2 * n + 1)) * self.dt

    def _kernel_run(self, U, G, n):
        """Take ``n`` compiled steps with stage inputs ``U`` and feedback gain ``G``."""
        if n == 0:
            return
        x = self._x.copy()
        u_last = self._u.copy()
        G = self._kernel.no_feedback if G is None else as_f64(G)
        done = self._kernel.run(x, self.dt, as_f64(U), G, n, u_last)
        self._x = x
        self._k += done
        if done < n:
            raise _diverged(self.t + self.dt, f'step {self._k + 1}, dt = {self.dt:.3g} s')
        self._u = u_last

    def _step_shape(self, theta, theta_dot, n):
        nn = self._n
        h = self.dt
        if callable(theta):
            if not callable(theta_dot):
                raise InvalidArgumentError('a callable `theta` needs a callable `theta_dot`')
            _check_vector(theta(self.t), 'theta(t)', nn)
            _check_vector(theta_dot(self.t), 'theta_dot(t)', nn)
            th, thd = theta, theta_dot
        else:
            if theta is None:
                raise InvalidArgumentError('shape mode needs `theta`')
            th0 = _check_vector(theta, 'theta', nn)
            thd0 = (np.zeros(nn) if theta_dot is None
                    else _check_vector(theta_dot, 'theta_dot', nn))
            ts = self.t

            def th(t):
                return th0 + (t - ts) * thd0

            def thd(t):
                return thd0
        for _ in range(n):
            self._shape_one(th, thd, h)

    def _shape_one(self, th, thd, h):
        t = self.t
        sa = (th(t), thd(t))
        sb = (th(t + 0.5 * h), thd(t + 0.5 * h))
        sc = (th(t + h), thd(t + h))
        self._shape_staged(sa, sb, sc)

    def _shape_staged(self, sa, sb, sc):
        nn, h, t = self._n, self.dt, self.t
        y = self._x[2 * nn:]
        yn = _rk4_shape(self._f_shape, t, y, h, sa, sb, sc)
        xn = np.concatenate((sc[0], sc[1], yn))
        self._accept(xn, t + h)

    def _torque_staged(self, ua, ub, uc):
        t = self.t
        self._accept(_rk4_torque(self._f_torque, t, self._x, self.dt, ua, ub, uc), t + self.dt)
        self._u = uc

    def _torque_rows(self, U):
        """Take ``(len(U) - 1) // 2`` steps with inputs ``U`` at t, t + h/2, t + h, ..."""
        if self._kernel is not None:
            self._kernel_run(U, None, (len(U) - 1) // 2)
            return
        for a in range(0, len(U) - 1, 2):
            self._torque_staged(U[a], U[a + 1], U[a + 2])

    def _accept(self, xn, t_new):
        if not np.isfinite(xn).all():
            raise _diverged(t_new, f'step {self._k + 1}, dt = {self.dt:.3g} s')
        self._x = xn
        self._k += 1
        return xn


# -- stability of the explicit step -----------------------------------------------
def _rk4_radius(direction):
    """Largest ``r`` with ``|R(r * direction)| <= 1`` for the RK4 polynomial R."""
    lo, hi = 0.0, 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        z = mid * direction
        if abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24) <= 1.0 + 1e-12:
            lo = mid
        else:
            hi = mid
    return lo


def rk4_step_limit(plant, mode='torque', x=None, u=None, control=None):
    r"""
    Estimate the largest stable RK4 step of ``plant`` near the state ``x``.

    The right-hand side is linearized by central differences at ``x``
    (default: nominal posture at rest) and input ``u`` (default zero) or,
    in torque mode, the state feedback ``u = control(0, x)`` (closed loop); for
    every eigenvalue :math:`\lambda` with :math:`\Re\lambda < 0` the step
    :math:`h` must keep :math:`|R(h\lambda)| \le 1` with
    :math:`R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`.  Returns the smallest
    such bound in s (``inf`` if the linearization has no decaying mode).
    For a nonlinear plant this is a local estimate: stay well below it.
    """
    mode = _check_mode(mode)
    n, p, ell = int(plant.n), int(plant.p), int(plant.n_actuators)
    x = plant.initial_state() if x is None else _check_vector(x, 'x', 2 * n + 2 * p)
    u = np.zeros(ell) if u is None else _check_vector(u, 'u', ell)
    if mode == 'torque' and control is not None:
        def f(z):
            return plant.rhs_torque(0.0, z, control(0.0, z))
        z0 = np.array(x, dtype=float)
    elif mode == 'torque':
        def f(z):
            return plant.rhs_torque(0.0, z, u)
        z0 = np.array(x, dtype=float)
    else:
        theta, theta_dot = x[:n], x[n:2 * n]

        def f(z):
            return plant.rhs_shape(0.0, z, theta, theta_dot)
        z0 = np.array(x[2 * n:], dtype=float)
    jac = np.empty((z0.size, z0.size))
    for i in range(z0.size):
        eps = 1e-6 * max(1.0, abs(z0[i]))
        zp, zm = z0.copy(), z0.copy()
        zp[i] += eps
        zm[i] -= eps
        jac[:, i] = (f(zp) - f(zm)) / (2 * eps)
    if not np.all(np.isfinite(jac)):
        raise _diverged(0.0, 'linearization for the step limit')
    eig = np.linalg.eigvals(jac)
    scale = max(np.max(np.abs(eig)), np.finfo(float).tiny)
    limit = math.inf
    for lam in eig:
        if lam.real < -1e-9 * scale:
            limit = min(limit, _rk4_radius(lam / abs(lam)) / abs(lam))
    return limit


# -- gait-driven simulation -----------------------------------------------------
@dataclass(frozen=True, eq=False)
class SimulationResult:
    """
    Sampled trajectory of a gait-driven simulation.

    Attributes
    ----------
    t : (N,) ndarray
        Sample times, ``samples_per_period`` per period, from 0 to ``periods * period``.
    theta, theta_dot : (N, n) ndarray
        Shape (nominal posture included) and its rate.
    w, v : (N, p) ndarray
        Centre-of-mass position and velocity.
    u : (N, l) ndarray or None
        Input applied (torque mode); ``None`` in shape mode.
    period : float
        Gait period in s.
    samples_per_period : int
    transient_periods : int
        Periods discarded by default by :meth:`average_velocity`.
    mode, method, dynamics, plant : str
    dt : float or None
        RK4 step (None for solve_ivp).
    speed_predicted : float
        The gait's predicted speed (4.10) (nan if unknown).
    nfev : int
        Right-hand-side evaluations.

    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    w: np.ndarray
    v: np.ndarray
    u: np.ndarray
    period: float
    samples_per_period: int
    transient_periods: int
    mode: str
    method: str
    dynamics: str
    plant: str
    dt: float = None
    speed_predicted: float = float('nan')
    nfev: int = 0

    @property
    def periods(self):
        """Return the number of whole periods simulated."""
        return (len(self.t) - 1) // self.samples_per_period

    def period_averages(self):
        """
        Average velocity over each period, (periods, p): ``(w(kT+T) - w(kT)) / T``.

        ``w`` is integrated exactly with ``v``, so the difference is the
        exact period average of ``v`` (up to the integration error).
        """
        idx = np.arange(self.periods + 1) * self.samples_per_period
        return np.diff(self.w[idx], axis=0) / self.period

    def _skip(self, skip_periods):
        skip = self.transient_periods if skip_periods is None else skip_periods
        skip = _check_count(skip, 'skip_periods', 0)
        if skip >= self.periods:
            raise InvalidArgumentError(
                f'`skip_periods` = {skip} leaves no whole period of the {self.periods} '
                'simulated')
        return skip

    def average_velocity(self, skip_periods=None):
        """
        Average velocity (p,) over the whole periods after ``skip_periods``.

        Default: ``transient_periods`` (half the simulated periods unless
        chosen), averaged over all the remaining whole periods.
        """
        skip = self._skip(skip_periods)
        i0, i1 = skip * self.samples_per_period, self.periods * self.samples_per_period
        return (self.w[i1] - self.w[i0]) / (self.t[i1] - self.t[i0])

    def average_speed(self, skip_periods=None):
        """Average velocity along the locomotion direction (first axis, m/s)."""
        return float(self.average_velocity(skip_periods)[0])

    def summary(self, skip_periods=None):
        """JSON-able dict: average speed, per-period averages, settings."""
        per = self.period_averages()[:, 0]
        skip = self._skip(skip_periods)
        last = per[-1]
        change = (abs(per[-1] - per[-2]) / max(abs(last), np.finfo(float).tiny)
                  if len(per) > 1 else None)
        pred = float(self.speed_predicted)
        return {
            'mode': self.mode,
            'method': self.method,
            'dynamics': self.dynamics,
            'plant': self.plant,
            'dt': self.dt,
            'period': self.period,
            'frequency': 2 * math.pi / self.period,
            'periods': self.periods,
            'skip_periods': skip,
            'speed_average': self.average_speed(skip),
            'velocity_average': [float(x) for x in self.average_velocity(skip)],
            'speed_predicted': pred if math.isfinite(pred) else None,
            'period_speeds': [float(x) for x in per],
            'last_period_change': None if change is None else float(change),
            'nfev': int(self.nfev),
        }


def _check_gait(plant, gait):
    B = np.asarray(gait.B)
    if B.shape != (plant.n, plant.n_actuators):
        raise InvalidArgumentError(
            f'gait is for {B.shape[0]} shape variables and {B.shape[1]} actuators; the plant '
            f'{plant.name!r} has {plant.n} and {plant.n_actuators}')


def simulate(plant, gait, periods=10, mode='torque', dt=None, method='rk4',
             transient_periods=None, samples_per_period=64, rtol=1e-8, atol=1e-10, x0=None):
    """
    Drive ``plant`` with ``gait`` for whole periods and sample the motion.

    Torque mode applies ``u(t) = Re[u_hat e^{j omega t}]`` from ``x0``
    (default: the nominal posture at rest), so a transient decays before
    the periodic regime; shape mode imposes ``theta(t) = eta + Re[theta_hat
    e^{j omega t}]`` and integrates ``w, v`` from ``w = v = 0`` (or ``x0``).

    Parameters
    ----------
    plant : Plant
        The plant to drive.
    gait : Gait
        The gait whose input (torque mode) or shape (shape mode) is applied.
    periods : int
        Whole periods to simulate (>= 1).
    mode : {'torque', 'shape'}
        Input mode (see the module docstring).
    dt : float, optional
        RK4 step bound in s; rounded down so that a whole number of steps
        spans each sample interval.  Default: the smaller of ``period/400``
        and half of :func:`rk4_step_limit`.
    method : str
        ``'rk4'`` (fixed step) or a :func:`scipy.integrate.solve_ivp` method
        (``'RK45'``, ``'DOP853'``, ``'LSODA'``, ``'BDF'``, ``'Radau'``, ``'RK23'``)
        with ``rtol``/``atol``.
    transient_periods : int, optional
        Periods that :meth:`SimulationResult.average_velocity` discards by
        default; ``periods // 2`` when omitted.
    samples_per_period : int
        Recorded samples per period (>= 4).
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp` (ignored by ``'rk4'``).
    x0 : (2n + 2p,) array_like, optional
        Initial state (default: the nominal posture at rest).

    """
    mode = _check_mode(mode)
    periods = _check_count(periods, 'periods', 1)
    spp = _check_count(samples_per_period, 'samples_per_period', 4)
    skip = periods // 2 if transient_periods is None else transient_periods
    skip = _check_count(skip, 'transient_periods', 0)
    if skip >= periods:
        raise InvalidArgumentError(
            f'`transient_periods` = {skip} must be smaller than `periods` = {periods}')
    if method not in METHODS:
        raise InvalidArgumentError(f'`method` must be one of {", ".join(METHODS)}, got '
                                   f'{method!r}')
    _check_gait(plant, gait)
    n, p = int(plant.n), int(plant.p)
    x0 = plant.initial_state() if x0 is None else _check_vector(x0, 'x0', 2 * n + 2 * p)
    if mode == 'shape':
        x0 = np.array(x0, dtype=float)
        start = gait.sample(0.0)
        x0[:n], x0[n:2 * n] = start['theta'], start['theta_dot']
    period = float(gait.period)
    t_rec = np.arange(periods * spp + 1) * (period / spp)
    common = {'period': period, 'samples_per_period': spp, 'transient_periods': skip,
              'mode': mode, 'method': method,
              'dynamics': getattr(plant, 'dynamics', 'bilinear'),
              'plant': str(getattr(plant, 'name', 'plant')),
              'speed_predicted': float(gait.speed)}
    if method == 'rk4':
        with np.errstate(over='ignore', invalid='ignore'):
            return _simulate_rk4(plant, gait, mode, x0, t_rec, spp, dt, common)
    return _simulate_ivp(plant, gait, mode, x0, t_rec, method, rtol, atol, common)


def _simulate_rk4(plant, gait, mode, x0, t_rec, spp, dt, common):
    period = common['period']
    h_rec = period / spp
    if dt is None:
        limit = rk4_step_limit(plant, mode, x0)
        dt = min(period / 400.0, 0.5 * limit)
    dt = _check_step(dt)
    sub = max(1, math.ceil(h_rec / dt - 1e-9))
    h = h_rec / sub
    stepper = PlantStepper(plant, h, mode, x0)
    ell = int(plant.n_actuators)
    rec = np.empty((len(t_rec), len(x0)))
    rec_u = np.empty((len(t_rec), ell)) if mode == 'torque' else None
    rec[0] = stepper._x
    periods = (len(t_rec) - 1) // spp
    stage = np.arange(2 * sub * spp + 1) * (0.5 * h)
    nfev = 0
    for k in range(periods):
        # Inputs at every RK4 stage of one period, from the gait in one call.
        s = gait.sample(k * period + stage)
        if mode == 'torque':
            uu = s['u']
            if k == 0:
                rec_u[0] = uu[0]
            uu = as_f64(uu)
            for i in range(spp):
                stepper._torque_rows(uu[2 * i * sub:2 * (i + 1) * sub + 1])
                rec[k * spp + i + 1] = stepper._x
                rec_u[k * spp + i + 1] = uu[2 * (i + 1) * sub]
        else:
            th, thd = s['theta'], s['theta_dot']
            for i in range(spp):
                for j in range(sub):
                    a = 2 * (i * sub + j)
                    stepper._shape_staged((th[a], thd[a]), (th[a + 1], thd[a + 1]),
                                          (th[a + 2], thd[a + 2]))
                rec[k * spp + i + 1] = stepper._x
        nfev += 4 * spp * sub
    return _result(plant, t_rec, rec, rec_u, common, dt=h, nfev=nfev)


def _simulate_ivp(plant, gait, mode, x0, t_rec, method, rtol, atol, common):
    n = int(plant.n)
    if mode == 'torque':
        def fun(t, x):
            return plant.rhs_torque(t, x, gait.sample(t)['u'])
        y0 = np.array(x0, dtype=float)
    else:
        def fun(t, y):
            s = gait.sample(t)
            return plant.rhs_shape(t, y, s['theta'], s['theta_dot'])
        y0 = np.array(x0[2 * n:], dtype=float)
    sol = solve_ivp(fun, (t_rec[0], t_rec[-1]), y0, method=method, t_eval=t_rec,
                    rtol=rtol, atol=atol)
    if not sol.success or not np.all(np.isfinite(sol.y)):
        raise SimulationDivergedError(f'solve_ivp ({method}) failed: {sol.message}')
    samples = gait.sample(t_rec)
    if mode == 'torque':
        rec, rec_u = sol.y.T, samples['u']
    else:
        rec = np.hstack((samples['theta'], samples['theta_dot'], sol.y.T))
        rec_u = None
    return _result(plant, t_rec, rec, rec_u, common, dt=None, nfev=sol.nfev)


def _result(plant, t_rec, rec, rec_u, common, dt, nfev):
    n, p = int(plant.n), int(plant.p)
    return SimulationResult(
        t=t_rec, theta=rec[:, :n], theta_dot=rec[:, n:2 * n],
        w=rec[:, 2 * n:2 * n + p], v=rec[:, 2 * n + p:], u=rec_u, dt=dt, nfev=int(nfev),
        **common)


# -- references and the joint servo of the plant node ---------------------------------
class HeldReference:
    r"""
    A commanded actuator trajectory between commands: extrapolate, then hold.

    After a command :math:`(\phi_c, \dot\phi_c, \ddot\phi_c)` valid at
    :math:`t_c` and for :math:`s = \min(\max(t - t_c, 0), h)`,

    .. math::

        \phi(t) = \phi_c + \dot\phi_c s + \tfrac12\ddot\phi_c s^2, \qquad
        \dot\phi(t) = \dot\phi_c + \ddot\phi_c s \text{ for } t - t_c < h,
        \text{ else } 0,

    so the reference follows the commanded motion (a Taylor extrapolation)
    through the hold window ``h`` (delivery delay plus a command interval or
    two) and then holds its position: continuous in position.  ``u_ff`` is
    an optional feedforward input.
    """

    def __init__(self, phi, phi_dot=None, t_c=0.0, hold=0.0, u_ff=None, phi_ddot=None):
        self.phi = np.array(phi, dtype=float)
        zero = np.zeros_like(self.phi)
        self.phi_dot = zero if phi_dot is None else np.array(phi_dot, dtype=float)
        self.phi_ddot = zero if phi_ddot is None else np.array(phi_ddot, dtype=float)
        self.t_c = float(t_c)
        self.hold = max(float(hold), 0.0)
        self.u_ff = None if u_ff is None else np.array(u_ff, dtype=float)
        self._zero = zero

    def position(self, t):
        """Return the reference position at ``t``."""
        s = min(max(t - self.t_c, 0.0), self.hold)
        return self.phi + s * (self.phi_dot + (0.5 * s) * self.phi_ddot)

    def velocity(self, t):
        """Return the reference velocity at ``t``."""
        s = t - self.t_c
        if s >= self.hold:
            return self._zero
        return self.phi_dot + max(s, 0.0) * self.phi_ddot

    def stopped(self, t):
        """Return the reference held at its position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        d = np.asarray(times, dtype=float)[:, None] - self.t_c
        s = np.clip(d, 0.0, self.hold)
        pos = self.phi + s * (self.phi_dot + (0.5 * s) * self.phi_ddot)
        vel = np.where(d >= self.hold, 0.0, self.phi_dot + np.maximum(d, 0.0) * self.phi_ddot)
        return pos, vel


class BlendedReference:
    r"""
    Switch from one reference to another with position and velocity continuous.

    At the switch time :math:`t_s` the new reference ``new`` and the old one
    differ by :math:`\Delta p, \Delta v`; over the blend time :math:`T_b`
    the difference is faded out with the cubic Hermite basis
    (:math:`\sigma = (t - t_s)/T_b`)

    .. math::

        r(t) = r_{new}(t) + h_{00}(\sigma)\Delta p + T_b h_{10}(\sigma)\Delta v,
        \quad h_{00} = 2\sigma^3 - 3\sigma^2 + 1,\; h_{10} = \sigma^3 - 2\sigma^2 + \sigma,

    and the velocity is its exact derivative, so that a prescribed shape
    stays consistent with its own rate (the thrust term of (2.6),
    :math:`A(\vartheta)^\top\dot\vartheta`, then integrates the path that is
    actually followed, without the jumps of a piecewise extrapolation).
    The velocity term may fade over a shorter time :math:`T_v \le T_b`
    (:math:`T_v h_{10}((t - t_s)/T_v)\Delta v`): its excursion is
    :math:`\tfrac{4}{27}T_v|\Delta v|`, which over a long engage blend can
    exceed the stream's own amplitude.
    """

    def __init__(self, new, old, t_s, blend):
        self.new = new
        self.t_s = float(t_s)
        self.blend = max(float(blend), 1e-12)
        self.vblend = self.blend
        self.dp = old.position(t_s) - new.position(t_s)
        self.dv = old.velocity(t_s) - new.velocity(t_s)
        self.u_ff = new.u_ff

    @classmethod
    def offset(cls, new, dp, dv, t_s, blend, velocity_blend=None):
        """
        Return ``new`` plus a given difference ``(dp, dv)`` at ``t_s``, faded out over ``blend``.

        The plant's engage blend keeps one such offset while the stream beneath
        it keeps changing, so a restarted stream is joined over the whole blend;
        ``velocity_blend`` (at most ``blend``) fades the velocity difference faster.
        """
        ref = cls.__new__(cls)
        ref.new = new
        ref.t_s = float(t_s)
        ref.blend = max(float(blend), 1e-12)
        ref.vblend = ref.blend if velocity_blend is None else min(
            max(float(velocity_blend), 1e-12), ref.blend)
        ref.dp = np.array(dp, dtype=float)
        ref.dv = np.array(dv, dtype=float)
        ref.u_ff = new.u_ff
        return ref

    def position(self, t):
        """Return the reference position at ``t``."""
        s = (t - self.t_s) / self.blend
        if s >= 1.0:
            return self.new.position(t)
        s = max(s, 0.0)
        out = self.new.position(t) + (2 * s ** 3 - 3 * s ** 2 + 1) * self.dp
        v = max((t - self.t_s) / self.vblend, 0.0)
        if v < 1.0:
            out = out + (self.vblend * (v ** 3 - 2 * v ** 2 + v)) * self.dv
        return out

    def velocity(self, t):
        """Return the reference velocity at ``t`` (the derivative of :meth:`position`)."""
        s = (t - self.t_s) / self.blend
        if s >= 1.0:
            return self.new.velocity(t)
        s = max(s, 0.0)
        out = self.new.velocity(t) + ((6 * s ** 2 - 6 * s) / self.blend) * self.dp
        v = max((t - self.t_s) / self.vblend, 0.0)
        if v < 1.0:
            out = out + (3 * v ** 2 - 4 * v + 1) * self.dv
        return out

    def stopped(self, t):
        """Return a reference held at the position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        times = np.asarray(times, dtype=float)
        pos, vel = sample_reference(self.new, times)
        s = (times - self.t_s) / self.blend
        if s[0] >= 1.0 and np.all(s >= 1.0):
            return pos, vel
        # Hermite basis in Horner form; s >= 1 rows get zero weights (the blend is over).
        on = s < 1.0
        s = np.where(on, np.maximum(s, 0.0), 1.0)
        b, bv = self.blend, self.vblend
        v = (times - self.t_s) / bv
        von = v < 1.0
        v = np.where(von, np.maximum(v, 0.0), 1.0)
        h = np.empty((4, s.size))
        h[0] = (2.0 * s - 3.0) * s * s + 1.0          # h00
        h[1] = bv * ((v - 2.0) * v + 1.0) * v         # T_v h10
        h[2] = (6.0 * s - 6.0) * s / b                # h00'
        h[3] = (3.0 * v - 4.0) * v + 1.0              # T_v h10' / T_v
        h[0, ~on] = 0.0
        h[2, ~on] = 0.0
        h[1, ~von] = 0.0
        h[3, ~von] = 0.0
        dpdv = np.stack((self.dp, self.dv))
        pos += h[:2].T @ dpdv
        vel += h[2:].T @ dpdv
        return pos, vel


def sample_reference(reference, times):
    """Positions and velocities (T, l) of any reference at ``times`` (vectorized if it can)."""
    sample = getattr(reference, 'sample', None)
    if callable(sample):
        pos, vel = sample(times)
        return np.array(pos, dtype=float), np.array(vel, dtype=float)
    pos = np.array([reference.position(t) for t in times], dtype=float)
    vel = np.array([reference.velocity(t) for t in times], dtype=float)
    return pos, vel


def servo_gains(J, B, D, bandwidth, damping=1.0):
    r"""
    PD gains of a joint servo with closed-loop poles at ``-bandwidth``.

    In actuator coordinates :math:`\phi = B^\top\theta` the nominal plant
    :math:`J\ddot\theta + D\dot\theta = Bu` has the inertia
    :math:`M = (B^\top J^{-1} B)^{-1}` and damping
    :math:`D_\phi = M B^\top J^{-1} D J^{-1} B M`.  With

    .. math::

        K_p = \omega_n^2 M + \omega_n D_\phi, \qquad K_d = 2\zeta\omega_n M

    each mode obeys :math:`s^2 + (d + 2\zeta\omega_n)s + \omega_n^2 + \omega_n d
    = 0`; for :math:`\zeta = 1` its roots are :math:`-\omega_n` and
    :math:`-(\omega_n + d)` whatever the damping-to-inertia ratio ``d``
    (damping-dominated swimmers included).  Returns ``(Kp, Kd)``, (l, l).
    """
    wn = _check_step(bandwidth, 'bandwidth')
    zeta = float(damping)
    if not math.isfinite(zeta) or zeta < 0:
        raise InvalidArgumentError(f'`damping` must be >= 0, got {damping!r}')
    J, B, D = (np.asarray(a, dtype=float) for a in (J, B, D))
    try:
        jib = np.linalg.solve(J, B)
        M = np.linalg.inv(B.T @ jib)
    except np.linalg.LinAlgError:
        raise InvalidArgumentError('the joint servo needs a nonsingular inertia J') from None
    M = 0.5 * (M + M.T)
    Dphi = M @ jib.T @ D @ jib @ M
    Dphi = 0.5 * (Dphi + Dphi.T)
    return wn ** 2 * M + wn * Dphi, 2 * zeta * wn * M


class JointServo:
    """
    State feedback ``u = Kp (phi_r - B^T theta) + Kd (phi_dot_r - B^T theta_dot) + u_ff``.

    Callable as ``control(t, x)`` for :meth:`PlantStepper.step`; the
    reference is a :class:`HeldReference` (set :attr:`reference`).
    """

    def __init__(self, B, kp, kd, n, reference):
        self.Bt = np.ascontiguousarray(np.asarray(B, dtype=float).T)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self._n = int(n)
        self.reference = reference

    def affine(self, times, size):
        """
        Write the servo as affine state feedback at ``times``: ``u = U[i] - G @ x``.

        Returns ``U`` (T, l) ``= Kp phi_r + Kd phi_dot_r + u_ff`` and ``G`` (l, size)
        ``= [Kp B^T, Kd B^T, 0]``, what compiled RK4 steps take
        (:meth:`PlantStepper.step` with ``control=`` a servo).
        """
        ref = self.reference
        pos, vel = sample_reference(ref, times)
        U = pos @ self.kp.T
        U += vel @ self.kd.T
        if ref.u_ff is not None:
            U += ref.u_ff
        key = (self.kp, self.kd, self.Bt, size)
        cached = getattr(self, '_gain', None)
        if cached is None or any(a is not b for a, b in zip(cached[0], key)):
            n = self._n
            G = np.zeros((self.kp.shape[0], size))
            G[:, :n] = self.kp @ self.Bt
            G[:, n:2 * n] = self.kd @ self.Bt
            G.setflags(write=False)
            self._gain = cached = (key, G)
        return U, cached[1]

    def __call__(self, t, x):
        """Return the servo input at time ``t`` and state ``x``."""
        ref, n, bt = self.reference, self._n, self.Bt
        u = (self.kp @ (ref.position(t) - bt @ x[:n])
             + self.kd @ (ref.velocity(t) - bt @ x[n:2 * n]))
        return u if ref.u_ff is None else u + ref.u_ff
