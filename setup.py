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

from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'rectifier_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'),
         glob(os.path.join('config', '*.yaml')) + glob(os.path.join('config', '*.xml'))),
        (os.path.join('share', package_name, 'launch'),
         glob(os.path.join('launch', '*.launch.py'))),
        (os.path.join('share', package_name, 'rviz'), glob(os.path.join('rviz', '*.rviz'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='The rectifier_ros authors',
    maintainer_email='rectifier-ros@example.com',
    description='Globally optimal sinusoidal gaits for mechanical rectifiers, with ROS 2 nodes.',
    license='Apache-2.0',
    extras_require={'test': ['pytest'], 'dask': ['dask[distributed]>=2026.8.0']},
    entry_points={
        'console_scripts': [
            'gait_planner = rectifier_ros.nodes.gait_planner:main',
            'cpg_oscillator = rectifier_ros.nodes.cpg_oscillator:main',
            'plant_sim = rectifier_ros.nodes.plant_sim:main',
            'rectifier_demo = rectifier_ros.nodes.demo:main',
            'rectifier-gait = rectifier_ros.cli:main',
        ],
    },
)
