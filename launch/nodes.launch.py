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
Start gait_planner, cpg_oscillator and plant_sim on one scenario parameter file.

    ros2 launch rectifier_ros nodes.launch.py params_file:=/path/to/my_robot.yaml \
        objective:=shape_rate dynamics:=bilinear use_sim_time:=true rviz:=true

``params_file`` is a scenario file in the format of ``config/*.yaml`` (``/**:
ros__parameters:``), loaded by all three nodes.  ``objective`` (empty = the file's)
overrides the planner's objective; ``dynamics`` and ``input_mode`` configure the plant.
With ``use_sim_time:=true`` the plant publishes ``/clock`` at real-time pace and every
node runs on it.  ``rviz:=true`` also opens RViz2 with ``rviz/rectifier.rviz``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import EqualsSubstitution
from launch.substitutions import LaunchConfiguration
from launch.substitutions import NotEqualsSubstitution
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'rectifier_ros'


def generate_launch_description():
    """Declare the arguments and the three nodes (plus RViz2 on request)."""
    params_file = LaunchConfiguration('params_file')
    objective = LaunchConfiguration('objective')
    use_sim_time = LaunchConfiguration('use_sim_time')
    sim_time = {'use_sim_time': use_sim_time}
    arguments = [
        DeclareLaunchArgument('params_file', description='scenario parameter file (ROS 2 '
                              'params format, as config/*.yaml)'),
        DeclareLaunchArgument('objective', default_value='',
                              description="planner objective; empty = the file's"),
        DeclareLaunchArgument('dynamics', default_value='nonlinear',
                              choices=['nonlinear', 'bilinear'], description='plant dynamics'),
        DeclareLaunchArgument('input_mode', default_value='shape', choices=['shape', 'torque'],
                              description='plant input: joint angles (servo) or torques'),
        DeclareLaunchArgument('use_sim_time', default_value='false', choices=['true', 'false'],
                              description='run every node on the /clock the plant publishes'),
        DeclareLaunchArgument('rviz', default_value='false', choices=['true', 'false'],
                              description='open RViz2 with rviz/rectifier.rviz'),
    ]
    planner_with_objective = Node(
        package=PACKAGE, executable='gait_planner', name='gait_planner', output='screen',
        parameters=[params_file, sim_time, {'objective': objective}],
        condition=IfCondition(NotEqualsSubstitution(objective, '')))
    planner = Node(
        package=PACKAGE, executable='gait_planner', name='gait_planner', output='screen',
        parameters=[params_file, sim_time],
        condition=IfCondition(EqualsSubstitution(objective, '')))
    oscillator = Node(
        package=PACKAGE, executable='cpg_oscillator', name='cpg_oscillator', output='screen',
        parameters=[params_file, sim_time])
    plant = Node(
        package=PACKAGE, executable='plant_sim', name='plant_sim', output='screen',
        parameters=[params_file, {'dynamics': LaunchConfiguration('dynamics'),
                                  'input_mode': LaunchConfiguration('input_mode'),
                                  'publish_clock': use_sim_time,
                                  'real_time_factor': 1.0}])
    rviz = Node(
        package='rviz2', executable='rviz2', name='rviz2', output='log',
        arguments=['-d', PathJoinSubstitution([FindPackageShare(PACKAGE), 'rviz',
                                               'rectifier.rviz'])],
        parameters=[sim_time], condition=IfCondition(LaunchConfiguration('rviz')))
    return LaunchDescription(arguments + [plant, oscillator, planner, planner_with_objective,
                                          rviz])
