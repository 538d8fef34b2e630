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

"""The x-y path of a body-frame link chain simulation: head and centre of mass."""

from pathlib import Path

import numpy as np

from .figure import plt, save
from ..models.link_chain.body_frame import world_path


def head_and_com_paths(frame, run):
    """
    World paths ``(com (N, 2), head (N, 2))`` of a body-frame simulation ``run``.

    ``frame`` is the :class:`~rectifier_ros.models.link_chain.body_frame.BodyFrame`
    of the simulated posture; the joint angles of ``run.theta`` and the heading
    ``run.w[:, 2] / rho`` place the head (the free end of link 1).
    """
    x, y, psi = world_path(run.w, run.v[:, :2], run.t, frame.yaw_radius)
    com = np.stack((x, y), axis=-1)
    theta = frame.link_angles(run.theta, psi)
    head = frame.chain.link_positions(theta, com)[:, 0, :]
    return com, head


def path_figure(frame, run, path, title=''):
    """Write the x-y path of the head and of the centre of mass; return the file path."""
    com, head = head_and_com_paths(frame, run)
    fig, ax = plt.subplots(figsize=(5.5, 5.0))
    ax.plot(head[:, 0], head[:, 1], lw=0.8, label='head')
    ax.plot(com[:, 0], com[:, 1], lw=1.6, label='centre of mass')
    ax.plot(com[:1, 0], com[:1, 1], 'ko', ms=4, label='start')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x (m, model axes)')
    ax.set_ylabel('y (m, model axes)')
    ax.set_title(title or 'path')
    ax.legend(loc='best', fontsize=8)
    ax.grid(True, lw=0.3)
    return save(fig, Path(path))
