<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_sim</name>
  <version>0.1.0</version>
  <description>HippoCampus AUV simulator node: integrates the plant step of hippo_core and publishes odometry, applied torques and /clock (lockstep or realtime), and for viewers the pose, /tf, /tf_static (map ENU to map_ned) and hull markers.</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>hippo_ros</exec_depend>
  <exec_depend>hippo_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>hippo_control_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
