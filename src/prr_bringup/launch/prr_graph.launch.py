"""ros2 launch prr_bringup prr_graph.launch.py scenario:=platform_collision

The same graph as `ros2 run prr_bringup bringup` (both read prr_bringup's config/graph.yaml).
The launch ends when the plant has simulated the scenario's duration.

- `namespace:=left` runs every node in `/left` on its own clock `/left/clock` (bringup
  `--namespace`): two graphs side by side on one ROS domain.
- `only:=prr_loop` starts only that container (or lone node; several comma-separated), as
  bringup `--only`: the rest of the graph runs on another machine of the domain.
- `record:=BAG` adds the bag recorder to the container, `visualize:=true` the visualizer.

What it starts is :func:`prr_bringup.launch_nodes.launch_nodes`; this file only makes
`launch_ros` Node actions of it, and imports `launch` only when `ros2 launch` calls it.
"""

from prr_bringup.launch_nodes import launch_nodes

ARGUMENTS = {
    "scenario": ("free_motion", "scenario name or YAML"),
    "namespace": ("", "namespace of the whole graph"),
    "only": ("", "start only these containers or lone nodes (comma-separated)"),
    "record": ("", "bag directory to record every topic to (empty: none)"),
    "visualize": ("false", "also start the visualizer"),
}


def _nodes(context):
    from launch.actions import Shutdown
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    arg = {k: LaunchConfiguration(k).perform(context) for k in ARGUMENTS}
    nodes = launch_nodes(
        arg["scenario"],
        arg["namespace"],
        arg["only"],
        record=arg["record"],
        visualize=arg["visualize"].lower() in ("true", "1", "yes"),
    )
    return [
        Node(**n.node_kwargs(), output="screen", on_exit=Shutdown() if n.ends_launch else None)
        for n in nodes
    ]


def generate_launch_description():
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(k, default_value=v, description=d)
                for k, (v, d) in ARGUMENTS.items()
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
