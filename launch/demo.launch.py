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
The closed loop on a shipped scenario: planner, oscillator and plant (the leech by default).

    ros2 launch rectifier_ros demo.launch.py
    ros2 launch rectifier_ros demo.launch.py scenario:=leech_bow objective:=torque_rate \
        dynamics:=bilinear use_sim_time:=true rviz:=true

``scenario`` names a file ``config/<scenario>.yaml`` installed with the package; the other
arguments are those of ``nodes.launch.py``, which this file includes.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch.substitutions import PathJoinSubstitution
from launch.substitutions import TextSubstitution
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'rectifier_ros'


def generate_launch_description():
    """Declare the arguments and include nodes.launch.py with the scenario's file."""
    share = FindPackageShare(PACKAGE)
    scenario = LaunchConfiguration('scenario')
    params_file = [PathJoinSubstitution([share, 'config', scenario]),
                   TextSubstitution(text='.yaml')]
    arguments = [
        DeclareLaunchArgument('scenario', default_value='leech',
                              description='shipped scenario (config/<scenario>.yaml)'),
        DeclareLaunchArgument('objective', default_value='',
                              description="planner objective; empty = the scenario's"),
        DeclareLaunchArgument('dynamics', default_value='nonlinear',
                              choices=['nonlinear', 'bilinear'], description='plant dynamics'),
        DeclareLaunchArgument('use_sim_time', default_value='false', choices=['true', 'false'],
                              description='run every node on the /clock the plant publishes'),
        DeclareLaunchArgument('rviz', default_value='false', choices=['true', 'false'],
                              description='open RViz2 with rviz/rectifier.rviz'),
    ]
    nodes = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(PathJoinSubstitution([share, 'launch',
                                                            'nodes.launch.py'])),
        launch_arguments={'params_file': params_file,
                          'objective': LaunchConfiguration('objective'),
                          'dynamics': LaunchConfiguration('dynamics'),
                          'input_mode': 'shape',
                          'use_sim_time': LaunchConfiguration('use_sim_time'),
                          'rviz': LaunchConfiguration('rviz')}.items())
    return LaunchDescription(arguments + [nodes])
