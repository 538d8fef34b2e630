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


"""
Whole-run simulation of a plant driven by a gait (:class:`~rectifier_ros.core.gait.Gait`).

:func:`simulate` drives a plant for whole periods, by the fixed-step RK4
:class:`~rectifier_ros.core.stepper.PlantStepper` or by
:func:`scipy.integrate.solve_ivp`, in torque or shape mode (see
:mod:`rectifier_ros.core.stepper`), and returns a :class:`SimulationResult`
whose average velocity over whole periods is the quantity (4.10) predicts.
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.integrate import solve_ivp

from .errors import InvalidArgumentError
from .plant import as_f64
from .stability import rk4_step_limit
from .stepper import _check_count, _check_mode, _check_step, _check_vector
from .stepper import PlantStepper, SimulationDivergedError

#: Methods of :func:`simulate`: fixed-step ``'rk4'`` or a solve_ivp method.
METHODS = ('rk4', 'RK45', 'RK23', 'DOP853', 'Radau', 'BDF', 'LSODA')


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
