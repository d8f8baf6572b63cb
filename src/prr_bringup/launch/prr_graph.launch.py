"""ros2 launch prr_bringup prr_graph.launch.py scenario:=platform_collision

The same graph as `ros2 run prr_bringup bringup` (both read prr_bringup's config/graph.yaml).
The launch ends when the plant has simulated the scenario's duration.

- `namespace:=left` runs every node in `/left` on its own clock `/left/clock` (bringup
  `--namespace`): two graphs side by side on one ROS domain.
- `only:=prr_loop` starts only that container (or lone node; several comma-separated), as
  bringup `--only`: the rest of the graph runs on another machine of the domain.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from prr_bringup.graph import ContainerSpec, load_graph


def _nodes(context):
    scenario = LaunchConfiguration("scenario").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    only = [p for p in LaunchConfiguration("only").perform(context).split(",") if p] or None
    nodes = []
    # Each process gets bringup's own ROS arguments: node classes (containers), namespace,
    # clock remap and parameters, keyed as rcl matches them in that namespace.
    for spec in load_graph(scenario or None, namespace=namespace, only=only):
        plant = "mujoco_plant" in (spec.names if isinstance(spec, ContainerSpec) else [spec.label])
        nodes.append(
            Node(
                package=spec.package,
                executable=spec.executable,
                arguments=spec.ros_args(),
                output="screen",
                on_exit=Shutdown() if plant else None,
            )
        )
    return nodes


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario", default_value="free_motion", description="scenario name or YAML"
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="namespace of the whole graph"
            ),
            DeclareLaunchArgument(
                "only",
                default_value="",
                description="start only these containers or lone nodes (comma-separated)",
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
