<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prr_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the prr graph: the graph description, the launch file, the bringup tool and the component container.</description>
  <maintainer email="prr@example.org">prr developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>prr_model</exec_depend>
  <exec_depend>prr_msgs_py</exec_depend>
  <exec_depend>prr_reaction</exec_depend>
  <exec_depend>prr_runtime</exec_depend>
  <exec_depend>prr_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
