<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_estimation</name>
  <version>0.1.0</version>
  <description>The navigation estimator node (hippo_core.estimator): sensor_msgs/Imu, FluidPressure and delayed PoseWithCovarianceStamped fixes in, nav_msgs/Odometry with covariance out, as robot_localization's ekf_node is used.</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>hippo_ros</exec_depend>
  <exec_depend>hippo_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
