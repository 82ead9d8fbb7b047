<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_bag</name>
  <version>0.1.0</version>
  <description>Recording of hippo runs to MCAP (rosbag2 layout, recorder node) and their analysis from the bag without a ROS environment.</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <!-- imported: analysis (hippo_core), recorder_node (hippo_ros, hippo_msgs, rclpy, rcl_interfaces,
       nav_msgs, rosgraph_msgs, geometry_msgs, tf2_msgs, visualization_msgs), rosbag2 (yaml: metadata.yaml),
       report (hippo_experiments.figures, which imports matplotlib) -->
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>hippo_ros</exec_depend>
  <exec_depend>hippo_msgs</exec_depend>
  <exec_depend>hippo_control_msgs</exec_depend>
  <exec_depend>hippo_experiments</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- not imported, but schemas.py reads their share/<pkg>/msg/*.msg files for the MCAP schemas of the
       recorded types (std_msgs/Header, builtin_interfaces/Time, geometry_msgs/Pose, ...) and the .json type
       descriptions beside them (type hashes) -->
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- visualization_msgs/Marker's texture field -->
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- mcap_ros2 (reader) is rosdistro's pip key mcap-ros2-support; mcap (writer, reader) has no rosdep key
       in rosdistro and comes with it (a pip dependency of mcap-ros2-support). The pip versions are pinned
       in requirements/ (pypi.lock, system-ros.txt). -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
