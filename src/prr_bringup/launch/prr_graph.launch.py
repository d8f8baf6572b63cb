"""ros2 launch prr_bringup prr_graph.launch.py scenario:=platform_collision

The same graph as `ros2 run prr_bringup bringup` (both read prr_bringup's config/graph.yaml).
The launch ends when the plant has simulated the scenario's duration.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from prr_bringup.graph import ContainerSpec, load_graph


def _nodes(context):
    scenario = LaunchConfiguration("scenario").perform(context)
    nodes = []
    for spec in load_graph(scenario or None):
        if isinstance(spec, ContainerSpec):  # its node classes and per-node parameters
            nodes.append(
                Node(
                    package=spec.package,
                    executable=spec.executable,
                    arguments=spec.ros_args(),
                    output="screen",
                    on_exit=Shutdown() if "mujoco_plant" in spec.names else None,
                )
            )
            continue
        params = ([str(spec.params_file)] if spec.params_file else []) + [spec.params]
        nodes.append(
            Node(
                package=spec.package,
                executable=spec.executable,
                name=spec.executable,
                parameters=params,
                output="screen",
                on_exit=Shutdown() if spec.executable == "mujoco_plant" else None,
            )
        )
    return nodes


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario", default_value="free_motion", description="scenario name or YAML"
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
