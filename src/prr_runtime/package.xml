<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prr_runtime</name>
  <version>0.1.0</version>
  <description>Node runtime of the prr graph: parameter declaration, QoS-aware publishers and subscriptions, the in-process bus, diagnostics, and the pure fault rules (sample gate, liveliness, source guard).</description>
  <maintainer email="prr@example.org">prr developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>prr_msgs_py</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
