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
Why the turning route is the curved posture: the yaw constraint form of route 2 (docs/steering.md).

Route 2 would impose the averaged (3.3) on axes 1 and 3 at each frequency,
:math:`\hat\vartheta^*G_i\hat\vartheta = -(Q_0\bar\xi)_i` with :math:`G_i =
\tfrac12\sum_k Q^{(2)}_{ik}\bar\xi_k - \tfrac12 j\omega S_i`.  About the straight
posture the mirror symmetry (y -> -y, joint angles -> -joint angles, yaw -> -yaw)
makes every quadratic yaw form vanish: :math:`G_3 = 0` at every frequency, so no
sinusoid about a straight body has a mean yaw torque and route 2 cannot turn
without a posture bias.  Prints :math:`\max_\omega\|G_3\|/\|G_1\|` at the
straight and at a curved posture, as JSON.
"""

import json
import sys

import numpy as np

from rectifier_ros.core.objectives import make_objective
from rectifier_ros.models.link_chain.body_bilinear import body_bilinearize
from rectifier_ros.models.link_chain.turning import curved_posture, plan_turn
from rectifier_ros.scenarios import load_scenario


def forms(model, objective, omega, xi):
    """Cost form X (over theta_hat; fully actuated) and the constraint forms G1, G3, c."""
    Z = model.impedance(omega, xi[0])
    Tu = np.linalg.solve(model.B.T @ model.B, model.B.T) @ Z
    X = objective.quadratic(model, np.array([omega]), None, Tu[None])[0]
    G, c = [], []
    for i in (0, 2):
        lam = model.Lambda[i]
        S = 0.5 * (lam - lam.T)
        Gi = 0.5 * np.einsum('kab,k->ab', model.Q2[i], xi) - 0.5j * omega * S
        G.append(0.5 * (Gi + Gi.conj().T))
        c.append(-(model.Q0 @ xi)[i])
    return 0.5 * (X + X.conj().T), G, np.array(c)


def main():
    sc = load_scenario('leech', {'link_chain.frame': 'body'})
    chain = sc.bundle.extras['chain']
    obj = make_objective('power')
    speed = -0.157
    omegas = np.geomspace(5.0, 80.0, 25)
    out = {}
    for label, kappa in (('straight', 0.0), ('curved (kappa = -2.03 1/m)', -2.0345895558550833)):
        eta = curved_posture(chain, np.zeros(chain.n), kappa)
        model = body_bilinearize(chain, eta)
        xi = np.array((speed, 0.0, 0.0))
        ratio = []
        for w in omegas:
            _, (G1, G3), _ = forms(model, obj, w, xi)
            ratio.append(np.linalg.norm(G3, 2) / np.linalg.norm(G1, 2))
        out[label] = {'yaw_form_over_speed_form_max': float(np.max(ratio)),
                      'Q0_forward_yaw': float(model.Q0[0, 2]),
                      'Q0_yaw_yaw': float(model.Q0[2, 2])}
    tp = plan_turn(chain, np.zeros(chain.n), speed, 0.5, sc.solve_kwargs())
    out['route1_curvature_for_0.5'] = tp.curvature
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == '__main__':
    main()
