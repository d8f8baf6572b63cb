<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prr_fts</name>
  <version>0.1.0</version>
  <description>Contact metrics from a force-torque sensor (ISO/TS 15066): the fts_evaluator node and its pure core.</description>
  <maintainer email="prr@example.org">prr developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>prr_msgs_py</exec_depend>
  <exec_depend>prr_runtime</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
