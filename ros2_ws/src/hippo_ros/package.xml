<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_ros</name>
  <version>0.1.0</version>
  <description>ROS 2 helpers shared by the hippo nodes: QoS profiles, parameter specs with descriptors and validation, stamp and message conversions, a run_node main that exits cleanly on signals.</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>hippo_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
