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
Nonlinear refinement of the globally optimal bilinear gait (section 5.2).

:func:`refine_gait` starts from the bilinear optimum and finds the gait of
one sinusoid per actuated joint that minimizes the same objective on the
nonlinear periodic motion of the joint-prescribed chain (:mod:`.chain`,
:mod:`.collocation`) at the target speed.  Continuation: the speed target
moves from the bilinear optimum's own nonlinear speed to the requested one
in steps, each SQP solve (:mod:`.optimize`) warm-started from the last, so
the local method follows the branch of the global bilinear optimum.  The
two baselines of :mod:`.baselines` are computed in the same run; the refined
gait is the cheapest feasible gait found, never costlier than the
speed-corrected baseline.  The discretization is checked at the end by
re-solving the optimum's periodic motion on a finer grid.
"""

from dataclasses import dataclass, field
import time

import numpy as np

from .baselines import (Evaluator, PeriodicSolveError, replanned, time_scaled)
from .chain import PrescribedJointChain
from .collocation import LATERAL, PeriodicCollocation, YAW
from .fourier import polynomial_terms
from .optimize import Problem, run_sqp, Scaling
from .symmetry import posture_symmetry
from ..core.errors import RectifierValueError
from ..core.gait import Gait
from ..core.objectives import make_objective
from ..core.solver import steady_speed

#: Collocation points per period, and the finer grid of the final check.
POINTS = 17
CHECK_POINTS = 33
#: Finest grid tried when the check on the finer grid fails (17 -> 33 -> 65).
MAX_POINTS = 65
#: Largest relative change of speed or cost allowed between the two grids.
DISCRETIZATION_RTOL = 1e-6
#: The refined speed must meet the target to this relative error.
SPEED_TOL = 1e-3
#: Continuation: the first step (fraction of the way from the start speed to the target);
#: a step whose SQP fails is halved, down to MIN_STEP.
CONTINUATION = 1.0
#: Smallest continuation step before the refinement gives up.
MIN_STEP = 1.0 / 64


@dataclass
class RefineResult:
    """
    Outcome of :func:`refine_gait`.

    ``status`` is ``'ok'`` or ``'failed'`` (``message`` names what failed; then
    ``gait`` is None and ``bilinear`` is the untouched bilinear optimum).
    Costs are cycle averages of the same objective on the nonlinear periodic
    motion: ``cost`` (refined gait), ``cost_bilinear_optimum`` (the bilinear
    optimum, at its own speed ``speed_bilinear_optimum``), ``cost_speed_corrected``
    (the cheaper of ``cost_time_scaled`` and ``cost_replanned``, named by
    ``speed_corrected_by``; ``replan_problem`` says why re-planning gave no
    baseline, if it did not).  ``status`` ``'skipped'``: there was no bilinear
    optimum to refine.  ``refine_time`` (wall) and ``refine_cpu_time`` cover
    the whole call, ``baseline_time`` and ``baseline_cpu_time`` the two baselines in it.
    """

    status: str
    message: str
    bilinear: Gait
    gait: Gait = None
    speed_target: float = float('nan')
    speed_nonlinear: float = float('nan')
    cost: float = float('nan')
    speed_bilinear_optimum: float = float('nan')
    cost_bilinear_optimum: float = float('nan')
    cost_time_scaled: float = float('nan')
    frequency_scale: float = float('nan')
    cost_replanned: float = float('nan')
    replan_speed: float = float('nan')
    cost_speed_corrected: float = float('nan')
    speed_corrected_by: str = None
    replan_problem: str = None
    lateral_speed: float = float('nan')
    yaw_rate: float = float('nan')
    symmetry: str = None
    kkt_residual: float = float('nan')
    discretization_change: float = float('nan')
    iterations: int = 0
    periodic_solves: int = 0
    refine_time: float = 0.0
    refine_cpu_time: float = 0.0
    baseline_time: float = 0.0
    baseline_cpu_time: float = 0.0
    collocation_points: int = POINTS
    steps: list = field(default_factory=list)

    @property
    def cost_ratio(self):
        """Return ``cost / cost_speed_corrected``."""
        return self.cost / self.cost_speed_corrected

    def summary(self):
        """JSON-able dict of the figures (not the gaits)."""
        keys = ('status', 'message', 'speed_target', 'speed_nonlinear', 'cost',
                'speed_bilinear_optimum', 'cost_bilinear_optimum', 'cost_time_scaled',
                'frequency_scale', 'cost_replanned', 'replan_speed', 'cost_speed_corrected',
                'speed_corrected_by', 'replan_problem', 'lateral_speed', 'yaw_rate',
                'symmetry', 'kkt_residual', 'discretization_change', 'iterations',
                'periodic_solves', 'refine_time', 'refine_cpu_time', 'baseline_time',
                'baseline_cpu_time', 'collocation_points')
        out = {k: getattr(self, k) for k in keys}
        out['cost_ratio'] = self.cost_ratio
        out['steps'] = list(self.steps)
        return out


def _gait_of(col, motion, model, like):
    """Return the :class:`Gait` of a periodic motion: first harmonics of shape and torque."""
    n, ell = col.system.n, col.system.ell
    g = motion.g
    theta_hat = g[4:4 + n] + 1j * g[4 + n:4 + 2 * n]
    u_hat = g[4 + 2 * n:4 + 2 * n + ell] + 1j * g[4 + 2 * n + ell:4 + 2 * n + 2 * ell]
    omega = float(motion.p[0])
    return Gait(omega=omega, u_hat=u_hat, theta_hat=theta_hat, eta=like.eta, B=like.B,
                cost=motion.cost, speed=steady_speed(model, theta_hat, omega),
                speed_target=like.speed_target, beta=like.beta, objective=like.objective,
                joint_names=like.joint_names)


def _clock(out, t0):
    out.refine_time = time.perf_counter() - t0[0]
    out.refine_cpu_time = time.process_time() - t0[1]


def refine_gait(plant, model, gait, objective=None, speed=None, replan=None,
                max_amplitude=None, amplitude_measure='shape_norm', points=POINTS,
                sqp_max_iter=None):
    """
    Refine a bilinear optimum on the nonlinear link chain (module docstring).

    Parameters
    ----------
    plant : LinkChainPlant
        The nonlinear chain (2.3) whose actuated joints the gait prescribes.
    model : BilinearRectifier
        The bilinear model the gait was planned on (objective weights, (4.10)).
    gait : Gait
        The bilinear optimum (start of the continuation, baseline).
    objective : str or Objective, optional
        The objective (default ``gait.objective``), evaluated on the nonlinear motion.
    speed : float, optional
        Target period-averaged forward speed (default ``gait.speed_target``).
    replan : callable, optional
        ``replan(speed) -> Gait``: the bilinear planner at another target, for the
        re-planned baseline (skipped when None).
    max_amplitude, amplitude_measure :
        The planner's amplitude bound, kept as an inequality on the first harmonics.
    points : int
        Collocation points per period (odd); doubled (2N - 1) up to
        :data:`MAX_POINTS` while the check on a grid twice as fine fails.
    sqp_max_iter : int, optional
        Iteration cap of each SQP solve.

    Returns
    -------
    RefineResult

    """
    t0 = (time.perf_counter(), time.process_time())
    target = float(gait.speed_target if speed is None else speed)
    out = RefineResult('failed', '', bilinear=gait, speed_target=target,
                       collocation_points=int(points))
    try:
        while True:
            result = _refine(out, plant, model, gait, objective, target, replan,
                             max_amplitude, amplitude_measure, int(points), sqp_max_iter, t0)
            if not (result.discretization_change > DISCRETIZATION_RTOL
                    and points < MAX_POINTS):
                return result
            # Too coarse a grid for this motion: the whole refinement again on a finer one.
            points = 2 * int(points) - 1
            out = RefineResult('failed', '', bilinear=gait, speed_target=target,
                               collocation_points=points)
    except (PeriodicSolveError, np.linalg.LinAlgError, FloatingPointError) as exc:
        out.status, out.gait = 'failed', None
        out.message = f'refinement failed: {exc}'
        _clock(out, t0)
        return out


def _refine(out, plant, model, gait, objective, target, replan, max_amplitude,
            amplitude_measure, points, sqp_max_iter, t0):
    system = PrescribedJointChain(plant)
    obj = make_objective(objective or gait.objective)
    terms = polynomial_terms(obj, model)
    col = PeriodicCollocation(system, terms, points)
    ev = Evaluator(col)
    out.symmetry = posture_symmetry(system)
    amplitude = None if max_amplitude is None else (str(amplitude_measure), float(max_amplitude))
    if amplitude is not None and amplitude[0] not in ('shape_norm', 'shape_max', 'actuator_norm',
                                                      'actuator_max'):
        raise RectifierValueError(f'refinement supports the amplitude measures shape_norm, '
                                  f'shape_max, actuator_norm, actuator_max; got {amplitude[0]!r}')
    start = ev.gait_motion(gait)
    out.speed_bilinear_optimum, out.cost_bilinear_optimum = start.speed, start.cost
    # Baselines (i) and (ii).
    tb = (time.perf_counter(), time.process_time())
    scale, scaled, _ = time_scaled(ev, gait, target)
    out.frequency_scale, out.cost_time_scaled = scale, scaled.cost
    candidates = [('time_scaling', scaled)]
    if replan is not None:
        try:
            planned, _, motion, _ = replanned(ev, replan, target, start.speed)
        except RectifierValueError as exc:
            out.replan_problem = str(exc)
        else:
            out.replan_speed, out.cost_replanned = planned, motion.cost
            candidates.append(('replanning', motion))
    name, corrected = min(candidates, key=lambda c: c[1].cost)
    out.baseline_time = time.perf_counter() - tb[0]
    out.baseline_cpu_time = time.process_time() - tb[1]
    out.cost_speed_corrected, out.speed_corrected_by = corrected.cost, name
    # Continuation from the bilinear optimum.
    held = {'half_period': (), 'mirror': ('lateral', 'yaw')}.get(out.symmetry, ('yaw',))
    scaling = Scaling(omega0=gait.omega, a0=float(np.max(np.abs(gait.phi_hat))),
                      cost0=abs(corrected.cost) or 1.0, speed0=target)
    problem = Problem(ev, scaling, held, amplitude)
    kwargs = {} if sqp_max_iter is None else {'max_iter': sqp_max_iter}
    x, ok, message = _continuation(problem, scaling.to_x(start.p), start.speed, target, out,
                                   kwargs)
    best = None
    if ok:
        best = ('refined', x)
    if best is None or problem.cost(x) > corrected.cost / scaling.cost0:
        # A costlier local optimum (or none): refine from the feasible baseline instead.
        x2, ok2, message2, it2 = run_sqp(problem, scaling.to_x(corrected.p), target, **kwargs)
        out.iterations += it2
        out.steps.append({'from': name, 'target': target, 'ok': ok2, 'iterations': it2,
                          'message': message2})
        if ok2 and (best is None or problem.cost(x2) < problem.cost(x)):
            best, message = ('refined from ' + name, x2), message2
    if best is None:
        out.message = f'refinement did not converge: {message}'
        out.status, out.gait = 'failed', None
        out.periodic_solves = ev.solves
        _clock(out, t0)
        return out
    motion = problem.motion(best[1])
    out.kkt_residual = problem.kkt_residual(best[1])
    if motion.cost > corrected.cost:
        motion, origin = corrected, f'speed-corrected baseline ({name}); SQP found no cheaper'
        out.kkt_residual = float('nan')
    else:
        origin = best[0]
    _finish(out, ev, col, system, terms, motion, model, gait, target, origin, message, t0)
    return out


def _continuation(problem, x, speed_start, target, out, kwargs):
    """
    Follow the speed target from ``speed_start`` to ``target``; return ``(x, ok, message)``.

    A step whose SQP fails is retried at half the step from the last accepted
    point, or from where the failed SQP stopped when that point is closer to
    its target speed than the accepted one (an iteration limit, not a lost branch).
    """
    done, step = 0.0, CONTINUATION
    message = ''
    while done < 1.0:
        frac = min(1.0, done + step)
        nu = speed_start + frac * (target - speed_start)
        x_new, ok, message, it = run_sqp(problem, x, nu, **kwargs)
        out.iterations += it
        out.steps.append({'from': 'bilinear optimum', 'target': nu, 'ok': ok,
                          'iterations': it, 'message': message})
        if ok:
            x, done = x_new, frac
            step = min(2.0 * step, 1.0)
            continue
        step *= 0.5
        if step < MIN_STEP:
            return x, False, message
        if it > 0 and np.all(np.isfinite(x_new)):
            try:
                reached = problem.motion(x_new).speed
            except PeriodicSolveError:
                continue
            if abs(reached - nu) < abs(problem.motion(x).speed - nu):
                x = x_new
    return x, True, message


def _finish(out, ev, col, system, terms, motion, model, gait, target, origin, message, t0):
    """Check the speed and the grid, fill the result."""
    fine = Evaluator(PeriodicCollocation(system, terms, max(CHECK_POINTS, 2 * col.count - 1)))
    check = fine.motion(motion.p, fine.col.initial_y(
        _gait_of(col, motion, model, gait).theta_hat, motion.speed))
    change = max(abs(check.speed - motion.speed) / abs(motion.speed),
                 abs(check.cost - motion.cost) / max(abs(motion.cost), 1e-300))
    out.discretization_change = change
    out.gait = _gait_of(col, motion, model, gait)
    out.speed_nonlinear, out.cost = motion.speed, motion.cost
    out.lateral_speed, out.yaw_rate = float(motion.g[LATERAL]), float(motion.g[YAW])
    out.periodic_solves = ev.solves + fine.solves
    _clock(out, t0)
    problems = []
    if abs(motion.speed - target) > SPEED_TOL * abs(target):
        problems.append(f'speed {motion.speed:.6g} misses the target {target:.6g} by more than '
                        f'{100 * SPEED_TOL:g} %')
    if change > DISCRETIZATION_RTOL:
        problems.append(f'{col.count} collocation points are too few (speed or cost changes '
                        f'by {change:.2g} on {fine.col.count})')
    if problems:
        out.status, out.gait = 'failed', None
        out.message = 'refinement failed: ' + '; '.join(problems)
        return
    out.status = 'ok'
    out.message = (f'{origin}: nonlinear speed {motion.speed:.6g} m/s (target {target:.6g}), '
                   f'cost {motion.cost:.6g} = {motion.cost / out.cost_speed_corrected:.4f} x the '
                   f'speed-corrected bilinear gait ({out.speed_corrected_by}); {message}')
