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
Figures (matplotlib, Agg back end; no ROS).  Plots import models and core, never the reverse.

* :mod:`.gait`: plans and simulations of any family (cost vs frequency,
  amplitude and phase, body snapshots, velocity over time) and the standard
  figure sets of ``rectifier-gait plan|simulate|figures --plot``;
* :mod:`.batoid`: wing contours, body-frame snapshots, cost vs frequency and
  mode shapes of the batoid (``rectifier-gait batoid-report --out``), and the
  comparison figures of ``rectifier-gait figures`` for a batoid scenario;
* :mod:`.figure`: the Agg back end and the PNG writer they share.
"""
