<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_viewer</name>
  <version>0.1.0</version>
  <description>Watching a hippo run (docs/viewer.md): view (scripts/view.sh: checks a bag and a layout, then Foxglove Studio 1.48 in headless Chromium takes the screenshots, viewer/) and the live node (scripts/launch.sh --live: every topic of the run as CDR over the Foxglove WebSocket protocol, foxglove-sdk).</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <!-- imported: view (hippo_bag.reader, hippo_bag.rosbag2, mcap), live_node (hippo_bag.recorder_node's
       topics and stamps, hippo_bag.schemas, hippo_ros, rclpy, foxglove-sdk), ws_compat (asyncio only) -->
  <exec_depend>hippo_bag</exec_depend>
  <exec_depend>hippo_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <!-- foxglove-sdk (PyPI, pinned in requirements/: pypi.lock, system-ros.txt) has no rosdep key; the
       browser side (Debian's chromium, npm packages in viewer/package-lock.json) is installed by
       scripts/setup.sh with its viewer option -->
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
