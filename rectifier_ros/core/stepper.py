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
Fixed-step classic Runge-Kutta (RK4) integration of a plant (:mod:`rectifier_ros.core.plant`).

Two input modes, as in (2.3)/(2.6):

* ``'torque'``: the input :math:`u(t)` drives the full state
  ``x = [theta, theta_dot, w, v]`` (first and second equation);
* ``'shape'``: :math:`\theta(t)` is prescribed and only ``[w, v]`` is
  integrated through the second equation, as the reference does when it
  imposes an observed motion (section 4.2.1).

:class:`PlantStepper` steps a plant for real-time use (the plant node) and
for :func:`~rectifier_ros.core.simulate.simulate`; the stability of its step
is estimated in :mod:`rectifier_ros.core.stability`.
"""

import math

import numpy as np

from .errors import InvalidArgumentError
from .plant import as_f64
from .validation import positive_finite

MODES = ('torque', 'shape')


class SimulationDivergedError(FloatingPointError):
    """
    The integrated state became non-finite (NaN or Inf).

    The integrator keeps the last finite state.  The explicit step was beyond
    the stability limit of the plant at the state reached: for a nonlinear
    plant that limit falls as its velocities grow (``rk4_step_limit`` at
    the nominal posture at rest does not bound it), so more
    :attr:`PlantStepper.substeps` (see
    :func:`~rectifier_ros.core.stability.spectral_radius`), a smaller step or a
    smaller input cures it.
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
    return positive_finite(dt, f'`{name}`')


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
        'stability limit of the plant at the state reached (it falls as the velocities '
        'grow; rk4_step_limit at rest does not bound it): use more substeps or a smaller '
        'step, or a smaller input')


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
        Step size in s (> 0).  Explicit RK4 is stable only for ``dt <=
        rk4_step_limit(plant, mode)`` (:mod:`rectifier_ros.core.stability`); a
        step that produces a non-finite state raises
        :class:`SimulationDivergedError` and leaves the state at its last finite
        value.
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

    Torque mode divides every step into :attr:`substeps` RK4 steps of
    ``dt / substeps`` (default 1): the time and the step count stay on the
    grid of ``dt``, and a non-finite state leaves the state at the last
    finite whole step.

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
        self._m = 1
        self.reset(x0)

    @property
    def substeps(self):
        """Return the RK4 steps each torque-mode step of ``dt`` is divided into."""
        return self._m

    @substeps.setter
    def substeps(self, value):
        self._m = _check_count(value, 'substeps', 1)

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

    def snapshot(self):
        """Return the state, step count and last input, for :meth:`restore`."""
        return self._x.copy(), self._k, self._u.copy()

    def restore(self, snapshot):
        """Return to a :meth:`snapshot` (time and step count included)."""
        x, k, u = snapshot
        self._x, self._k, self._u = x.copy(), int(k), u.copy()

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
            rows = 2 * max(n, 1) * self._m + 1
            if U.shape != (rows, self._l) or not np.isfinite(U).all():
                raise InvalidArgumentError(
                    f'`control.affine` must give finite inputs of shape ({rows}, '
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
        if self._m > 1:
            self._step_torque_sub(u, control, n)
            return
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

    def _step_torque_sub(self, u, control, n):
        """Python torque-mode steps of ``dt``, each of :attr:`substeps` RK4 steps."""
        f, m = self._f_torque, self._m
        h = self.dt / m
        if control is not None:
            if u is not None:
                raise InvalidArgumentError('give either `u` or `control`, not both')
            if not callable(control):
                raise InvalidArgumentError('`control` must be callable as control(t, x)')
            _check_vector(control(self.t, self._x), 'control(t, x)', self._l)
        elif callable(u):
            _check_vector(u(self.t), 'u(t)', self._l)
        else:
            uu = np.zeros(self._l) if u is None else _check_vector(u, 'u', self._l)
        x = self._x
        for _ in range(n):
            t0 = self.t
            for j in range(m):
                t = t0 + j * h
                if control is not None:
                    x, uc = _rk4_feedback(f, control, t, x, h)
                elif callable(u):
                    uc = np.asarray(u(t + h), dtype=float)
                    x = _rk4_torque(f, t, x, h, u(t), u(t + 0.5 * h), uc)
                else:
                    uc = uu
                    x = _rk4_torque(f, t, x, h, uu, uu, uu)
            x = self._accept(x, t0 + self.dt)
            self._u = np.array(uc, dtype=float)

    def _stage_times(self, n):
        """Return the RK4 stage times of the next ``n`` steps: t, t + h/2, ..., t + n h."""
        if self._m > 1:
            return self.t + (0.5 * self.dt / self._m) * np.arange(2 * n * self._m + 1)
        return self._t0 + (self._k + 0.5 * np.arange(2 * n + 1)) * self.dt

    def _kernel_run(self, U, G, n):
        """Take ``n`` compiled steps with stage inputs ``U`` and feedback gain ``G``."""
        if n == 0:
            return
        if self._m > 1:
            self._kernel_run_sub(U, G, n)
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

    def _kernel_run_sub(self, U, G, n):
        """Compiled steps of ``dt``, each of :attr:`substeps` RK4 steps, whole steps kept."""
        m = self._m
        h = self.dt / m
        G = self._kernel.no_feedback if G is None else as_f64(G)
        U = as_f64(U)
        u_last = self._u.copy()
        for i in range(n):
            rows = U if U.shape[0] == 1 else U[2 * m * i:2 * m * (i + 1) + 1]
            x = self._x.copy()
            done = self._kernel.run(x, h, np.ascontiguousarray(rows), G, m, u_last)
            if done < m:
                raise _diverged(self.t + self.dt, f'step {self._k + 1}, dt = {self.dt:.3g} s '
                                f'in {m} substeps')
            self._x = x
            self._k += 1
            self._u = u_last.copy()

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
