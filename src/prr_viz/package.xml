<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prr_viz</name>
  <version>0.1.0</version>
  <description>Watching a run: RViz/Foxglove markers of the robot, the partner, the line of action and the reaction (the visualizer node).</description>
  <maintainer email="prr@example.org">prr developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>prr_model</exec_depend>
  <exec_depend>prr_msgs_py</exec_depend>
  <exec_depend>prr_runtime</exec_depend>
  <exec_depend>prr_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
