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
Concrete rectifiers (disk-mass, link chain, batoid) that build a bilinear model.

One subpackage per family (:mod:`.smr`, :mod:`.link_chain`, :mod:`.batoid`),
each with ``params.py`` (``PARAMETERS``), ``build.py`` (``build`` ->
``ModelBundle``) and the modules of its mechanics; :mod:`.registry` names the
families and resolves their parameters.  Nothing here imports plots, the
command line or rclpy.
"""
