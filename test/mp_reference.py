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
An independent, high-precision (mpmath) evaluation of Lemma 1 + Lemma 2.

Forms X(omega), Y(omega) exactly as (3.5) prints them, in ``dps`` digits,
and finds lambda_o by Newton's method on f(lambda) = lambda_min(X - lambda Y)
from the Rayleigh bound of Y's top eigenvector (the same mathematics as the
solver, none of its code or floating-point error).
"""

import mpmath as mp
import numpy as np


def _mat(a):
    a = np.asarray(a)
    return mp.matrix([[mp.mpc(complex(x)) for x in row] for row in a])


def mp_lambda(model, pi_matrix, speed, omega, dps=40):
    """lambda_o at one frequency; ``pi_matrix`` is Pi(j omega) (numpy, exact entries)."""
    with mp.workdps(dps):
        w = mp.mpf(omega)
        nu = mp.mpf(speed)
        lam1 = _mat(model.Lambda[0])
        Z = nu * lam1 + _mat(model.K) + 1j * w * _mat(model.D) - w ** 2 * _mat(model.J)
        B = _mat(model.B)
        P = mp.lu_solve(Z, B) if B.cols == 1 else Z ** -1 * B
        ell = B.cols
        G = mp.matrix(model.n + ell, ell)
        for i in range(model.n):
            for j in range(ell):
                G[i, j] = P[i, j]
        for j in range(ell):
            G[model.n + j, j] = 1
        Pi = _mat(pi_matrix)
        X = G.H * Pi * G * mp.mpf('0.5')
        S = (lam1 - lam1.T) * (1j * w / 2)
        H = S - nu * _mat(model.Qd)
        Y = P.H * H * P / (2 * mp.mpf(model.a1) * nu)
        X = (X + X.H) / 2
        Y = (Y + Y.H) / 2
        ey, vy = mp.eighe(Y)
        k = max(range(ell), key=lambda i: ey[i])
        y = vy[:, k]
        lam = mp.re((y.H * X * y)[0] / (y.H * Y * y)[0])
        for _ in range(200):
            e, v = mp.eighe(X - lam * Y)
            i = min(range(ell), key=lambda j: e[j])
            z = v[:, i]
            f = e[i]
            slope = mp.re((z.H * Y * z)[0])
            step = f / slope
            lam = lam + step
            if abs(step) < mp.mpf(10) ** (-dps + 5) * (1 + abs(lam)):
                break
        return float(lam)
