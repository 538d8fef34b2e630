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
Quadratic gait objectives :math:`\Pi(j\omega)` (Table 3.1) and their combinations.

The cost of a gait is the cycle average (3.1)

.. math::

    \frac1T\int_0^T \begin{bmatrix}\vartheta\\u\end{bmatrix}^\top
    \overset{\circ}{\Pi}\begin{bmatrix}\vartheta\\u\end{bmatrix} dt
    = \tfrac12 \begin{bmatrix}\hat\vartheta\\\hat u\end{bmatrix}^*
      \Pi(j\omega)\begin{bmatrix}\hat\vartheta\\\hat u\end{bmatrix}

for a sinusoid (Lemma 6).  An objective maps a model and frequencies to the
Hermitian :math:`(n + l) \times (n + l)` matrices :math:`\Pi(j\omega)` and
their derivatives in :math:`\omega`.

Adding an objective: subclass :class:`Objective` and implement
:meth:`Objective.pi` (and :meth:`Objective.dpi`), or -- for anything
polynomial in :math:`\omega` -- build a :class:`PolynomialObjective` from its
coefficient matrices, ``Pi(w) = sum_k w**k M_k``::

    def my_term(model):
        n, l = model.n, model.n_actuators
        M = np.zeros((n + l, n + l), complex)
        M[:n, :n] = my_weight           # acts on the shape perturbation
        return {2: M}                   # multiplied by omega**2
    objective = PolynomialObjective('my_term', my_term)
"""

import abc

import numpy as np

from .errors import InvalidArgumentError
from .validation import as_real_array, check_psd, check_symmetric


class Objective(abc.ABC):
    r"""A quadratic objective :math:`\Pi(j\omega)`; subclasses implement :meth:`pi`."""

    name = 'objective'

    @abc.abstractmethod
    def pi(self, model, omega):
        r"""Return :math:`\Pi(j\omega)`, shape (len(omega), n + l, n + l)."""

    @abc.abstractmethod
    def dpi(self, model, omega):
        r"""Return :math:`d\Pi/d\omega`, same shape as :meth:`pi`."""

    def quadratic(self, model, omega, Tq, Tu):
        r"""
        Return :math:`X = \tfrac12 T^* \Pi(j\omega) T` with :math:`T = [T_q; T_u]`.

        ``Tq`` (K, n, r) and ``Tu`` (K, l, r) map the unknown to the shape and
        input phasors; (K, r, r) result.  ``Tq=None`` means the identity
        (r = n: the unknown is the shape phasor itself).  Subclasses may
        exploit structure.
        """
        if Tq is None:
            Tq = np.broadcast_to(np.eye(model.n, dtype=complex), (Tu.shape[0], model.n, model.n))
        G = np.concatenate((Tq, Tu), axis=1)
        GH = np.conj(np.swapaxes(G, 1, 2))
        return 0.5 * GH @ self.pi(model, omega) @ G

    def shape_coefficients(self, model, tu):
        r"""
        Return ``{p: C_p}`` with :math:`X_\vartheta(\omega) = \sum_p \omega^p C_p`, or None.

        :math:`X_\vartheta = \tfrac12 [I; T_u]^* \Pi(j\omega) [I; T_u]` is the cost
        form (3.5) over all shapes (:meth:`quadratic` with ``Tq=None``) for
        :math:`T_u(\omega) = \sum_i \omega^i T_i`, ``tu`` the (l, n) matrices
        :math:`T_i`.  None means that the form is not a polynomial in omega
        (the default: :meth:`quadratic` forms it at each frequency).
        """
        return None

    def definite_shift(self, model, speed):
        r"""
        Return a lambda_s with X - lambda_s Y usually positive definite (speed-up hint).

        0 for objectives with :math:`\Pi \succeq 0`; see :func:`power`.
        """
        return 0.0

    # Combinations: ``2 * power + torque``.
    def __add__(self, other):
        return WeightedSum([(1.0, self), (1.0, other)])

    def __rmul__(self, weight):
        return WeightedSum([(weight, self)])

    def __repr__(self):
        return f'<{type(self).__name__} {self.name}>'


class PolynomialObjective(Objective):
    r"""
    :math:`\Pi(j\omega) = \sum_k \omega^k M_k` with Hermitian ``M_k``.

    Parameters
    ----------
    name : str
        Objective name.
    coefficients : callable
        ``coefficients(model) -> {k: M_k}`` with ``M_k`` of shape
        (n + l, n + l); evaluated once per model and cached.

    """

    def __init__(self, name, coefficients, definite_shift=None):
        self.name = name
        self._coefficients = coefficients
        self._shift = definite_shift
        self._cache_model = None
        self._cache = None
        self._blocks = None

    def coefficients(self, model):
        """Return ``{k: M_k}`` for ``model`` (Hermitian, validated)."""
        if self._cache_model is not model:
            raw = self._coefficients(model)
            size = model.n + model.n_actuators
            coeffs = {}
            for k, M in raw.items():
                M = np.asarray(M, dtype=complex)
                if M.shape != (size, size):
                    raise InvalidArgumentError(
                        f'objective {self.name}: coefficient of omega**{k} has shape '
                        f'{M.shape}; expected ({size}, {size})')
                if not np.all(np.isfinite(M)):
                    raise InvalidArgumentError(
                        f'objective {self.name}: coefficient of omega**{k} must be finite')
                if not np.allclose(M, M.conj().T, rtol=1e-10,
                                   atol=1e-12 * max(np.abs(M).max(), 1e-300)):
                    raise InvalidArgumentError(
                        f'objective {self.name}: coefficient of omega**{k} is not Hermitian')
                coeffs[int(k)] = 0.5 * (M + M.conj().T)
            blocks = []
            n = model.n
            for k, M in coeffs.items():
                parts = (M[:n, :n], M[:n, n:], M[n:, n:])
                blocks.append((k,) + tuple(P if np.any(P) else None for P in parts))
            self._cache_model, self._cache, self._blocks = model, coeffs, blocks
        return self._cache

    def _nonzero_blocks(self, model):
        """Return ``[(k, M_qq, M_qu, M_uu)]`` of ``M_k``, a block None where it is zero."""
        self.coefficients(model)
        return self._blocks

    def pi(self, model, omega):
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        size = model.n + model.n_actuators
        out = np.zeros((w.size, size, size), dtype=complex)
        for k, M in self.coefficients(model).items():
            out += (w ** k)[:, None, None] * M
        return out

    def definite_shift(self, model, speed):
        return 0.0 if self._shift is None else float(self._shift(model, speed))

    def quadratic(self, model, omega, Tq, Tu):
        # Block-sparse evaluation: no (K, n + l, n + l) stack is formed.
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        ident = Tq is None                      # Tq = I (see Objective.quadratic)
        TqH = None if ident else np.conj(np.swapaxes(Tq, 1, 2))
        TuH = np.conj(np.swapaxes(Tu, 1, 2))
        r = Tu.shape[2]
        out = np.zeros((w.size, r, r), dtype=complex)
        for k, Mqq, Mqu, Muu in self._nonzero_blocks(model):
            part = 0
            if Mqq is not None:
                part = part + (Mqq if ident else TqH @ (Mqq @ Tq))
            if Mqu is not None:
                cross = Mqu @ Tu if ident else TqH @ (Mqu @ Tu)
                part = part + cross + np.conj(np.swapaxes(cross, 1, 2))
            if Muu is not None:
                part = part + TuH @ (Muu @ Tu)
            if k:
                part = part * (w ** k)[:, None, None]
            out = out + part
        return 0.5 * out

    def shape_coefficients(self, model, tu):
        r"""
        Coefficients of :math:`X_\vartheta(\omega) = \sum_p \omega^p C_p` (3.5).

        With :math:`\Pi = \sum_k \omega^k M_k` and :math:`T_u = \sum_i \omega^i T_i`:
        :math:`M_{k,qq}/2` at power k and :math:`(M_{k,qu} T_i + T_i^* M_{k,qu}^*)/2`
        at k + i.  None where an input block :math:`M_{k,uu}` is nonzero: the
        expansion of :math:`T_u^* M_{k,uu} T_u` in powers of omega would lose
        the relative accuracy of a :math:`T_u` much smaller than its terms (near
        a resonance of Z), which :meth:`quadratic` keeps.
        """
        out = {}

        def add(power, C):
            out[power] = out[power] + C if power in out else C

        for k, Mqq, Mqu, Muu in self._nonzero_blocks(model):
            if Muu is not None:
                return None
            if Mqq is not None:
                add(k, 0.5 * Mqq)
            if Mqu is not None:
                for i, Ti in enumerate(tu):
                    cross = Mqu @ Ti
                    add(k + i, 0.5 * (cross + cross.conj().T))
        return out

    def dpi(self, model, omega):
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        size = model.n + model.n_actuators
        out = np.zeros((w.size, size, size), dtype=complex)
        for k, M in self.coefficients(model).items():
            if k:
                out += (k * w ** (k - 1))[:, None, None] * M
        return out


class WeightedSum(Objective):
    r"""A nonnegative combination :math:`\sum_i w_i \Pi_i` (at least one w_i > 0)."""

    def __init__(self, terms, name=None):
        flat = []
        for weight, obj in terms:
            try:
                weight = float(weight)
            except (TypeError, ValueError):
                raise InvalidArgumentError(f'objective weight must be a number, got {weight!r}'
                                           ) from None
            if not np.isfinite(weight) or weight < 0:
                raise InvalidArgumentError(
                    f'objective weights must be finite and >= 0, got {weight} for '
                    f'{getattr(obj, "name", obj)}')
            if not isinstance(obj, Objective):
                raise InvalidArgumentError(f'not an objective: {obj!r}')
            if isinstance(obj, WeightedSum):
                flat.extend((weight * w, o) for w, o in obj.terms)
            else:
                flat.append((weight, obj))
        if not flat or not any(w > 0 for w, _ in flat):
            raise InvalidArgumentError('a weighted sum of objectives needs a positive weight')
        self.terms = tuple(flat)
        self.name = name or ' + '.join(
            o.name if w == 1 else f'{w:g}*{o.name}' for w, o in self.terms if w > 0)

    def pi(self, model, omega):
        return sum(w * o.pi(model, omega) for w, o in self.terms if w > 0)

    def dpi(self, model, omega):
        return sum(w * o.dpi(model, omega) for w, o in self.terms if w > 0)

    def quadratic(self, model, omega, Tq, Tu):
        return sum(w * o.quadratic(model, omega, Tq, Tu) for w, o in self.terms if w > 0)

    def shape_coefficients(self, model, tu):
        """Return the weighted sum of the terms' coefficients, None if a term has none."""
        out = {}
        for w, o in self.terms:
            if w > 0:
                coefficients = o.shape_coefficients(model, tu)
                if coefficients is None:
                    return None
                for power, C in coefficients.items():
                    out[power] = out[power] + w * C if power in out else w * C
        return out

    def definite_shift(self, model, speed):
        # X - sum_i w_i s_i Y = sum_i w_i (X_i - s_i Y): a sum of (usually) definite terms.
        return sum(w * o.definite_shift(model, speed) for w, o in self.terms if w > 0)


def _blocks(model, shape=None, input_=None, cross=None):
    n, ell = model.n, model.n_actuators
    M = np.zeros((n + ell, n + ell), dtype=complex)
    if shape is not None:
        M[:n, :n] = shape
    if input_ is not None:
        M[n:, n:] = input_
    if cross is not None:
        M[:n, n:] = cross
        M[n:, :n] = cross.conj().T
    return M


def shape_weight(model, weight=None):
    r"""
    Resolve a shape weighting :math:`W^\top W` (n x n).

    ``None`` means the actuator displacements, :math:`W = B^\top` (joint
    angles for a link chain); a string names ``model.weights[...]``; an
    (n, n) array is used as :math:`W^\top W`; an (r, n) array as ``W``.
    """
    if weight is None:
        return model.B @ model.B.T
    if isinstance(weight, str):
        try:
            return model.weights[weight]
        except KeyError:
            raise InvalidArgumentError(
                f'model {model.name!r} has no shape weight {weight!r} '
                f'(has: {", ".join(sorted(model.weights)) or "none"})') from None
    W = as_real_array(weight, 'shape weight W', (None, model.n), error=InvalidArgumentError)
    if W.shape[0] == model.n:
        try:
            return check_psd(check_symmetric(W, 'W^T W', InvalidArgumentError),
                             'W^T W', InvalidArgumentError)
        except InvalidArgumentError:
            pass
    return W.T @ W


def perturbation():
    r"""Perturbation from eta, :math:`\|\vartheta\|^2` (Table 3.1, row 1)."""
    return PolynomialObjective('perturbation', lambda m: {0: _blocks(m, shape=np.eye(m.n))})


def shape(weight=None, name='shape'):
    r"""Shape magnitude :math:`\|W\vartheta\|^2`; W defaults to :math:`B^\top`."""
    return PolynomialObjective(name, lambda m: {0: _blocks(m, shape=shape_weight(m, weight))})


def shape_rate(weight=None, name='shape_rate'):
    r"""Shape derivative :math:`\|W\dot\vartheta\|^2`: :math:`\omega^2 W^\top W`."""
    return PolynomialObjective(name, lambda m: {2: _blocks(m, shape=shape_weight(m, weight))})


def torque(name='torque'):
    r"""Input torque :math:`\|u\|^2`."""
    return PolynomialObjective(name, lambda m: {0: _blocks(m, input_=np.eye(m.n_actuators))})


def torque_rate(name='torque_rate'):
    r"""Input torque rate :math:`\|\dot u\|^2`: :math:`\omega^2 I`."""
    return PolynomialObjective(name, lambda m: {2: _blocks(m, input_=np.eye(m.n_actuators))})


def power():
    r"""
    Input power :math:`\dot\theta^\top B u`: :math:`\tfrac12[0, -j\omega B; j\omega B^\top, 0]`.

    On the speed constraint the cycle-average power is (with the first
    equation of (3.4) and (3.3))

    .. math:: \tfrac12\hat\vartheta^*(\omega^2 D - \nu^2 Q_1)\hat\vartheta
              - a_1\nu^2\,\hat u^* Y \hat u,

    so :math:`X + a_1\nu^2 Y` is positive definite wherever
    :math:`\omega^2 D \succ \nu^2 Q_1`: ``definite_shift`` is
    :math:`-a_1\nu^2`, which lets the solver use one Cholesky factorization
    although X itself is indefinite.
    """
    return PolynomialObjective('power', lambda m: {1: _blocks(m, cross=-0.5j * m.B)},
                               definite_shift=lambda m, v: -m.a1 * v * v)


#: Named objectives (``make_objective``); the batoid names use T_c (4.13).  ``shape`` is
#: the shape *derivative*, as section 3.2.2 labels its leech result ("16.0 rad/s
#: (shape)"); ``shape_rate`` is the same objective, ``shape_magnitude`` Table 3.1's row 2.
OBJECTIVES = {
    'perturbation': perturbation,
    'shape': lambda: shape_rate(name='shape'),
    'shape_rate': shape_rate,
    'shape_magnitude': lambda: shape(name='shape_magnitude'),
    'torque': torque,
    'torque_rate': torque_rate,
    'power': power,
    'curvature': lambda: shape('curvature', name='curvature'),
    'curvature_rate': lambda: shape_rate('curvature', name='curvature_rate'),
    'actuation': lambda: torque(name='actuation'),
    'actuation_rate': lambda: torque_rate(name='actuation_rate'),
}


def make_objective(spec):
    """
    Return an :class:`Objective` from a name, a ``{name: weight}`` dict, or an Objective.

    ``'power+0.5*torque'`` is accepted as well.
    """
    if isinstance(spec, Objective):
        return spec
    if isinstance(spec, dict):
        return WeightedSum([(w, make_objective(k)) for k, w in spec.items()])
    if not isinstance(spec, str):
        raise InvalidArgumentError(f'objective must be a name or an Objective, got {spec!r}')
    if '+' in spec or '*' in spec:
        terms = []
        for part in spec.split('+'):
            weight, _, name = part.strip().rpartition('*')
            try:
                w = float(weight) if weight else 1.0
            except ValueError:
                raise InvalidArgumentError(
                    f'bad objective weight {weight!r} in {spec!r}') from None
            terms.append((w, make_objective(name.strip())))
        return WeightedSum(terms, name=spec.replace(' ', ''))
    try:
        return OBJECTIVES[spec]()
    except KeyError:
        raise InvalidArgumentError(
            f'unknown objective {spec!r}; expected one of {", ".join(OBJECTIVES)}') from None


def blend(objective, beta):
    r"""Return :math:`(1-\beta)\Pi_a + \beta\Pi_o` (3.2) with :math:`\Pi_a` = perturbation."""
    beta = float(beta)
    if not 0.0 <= beta <= 1.0:
        raise InvalidArgumentError(f'beta must lie in [0, 1], got {beta}')
    obj = make_objective(objective)
    if beta == 1.0:
        return obj
    return WeightedSum([(1.0 - beta, perturbation()), (beta, obj)],
                       name=f'blend({obj.name}, beta={beta:.6g})')
