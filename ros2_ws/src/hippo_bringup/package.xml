<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the hippo suite: the launcher behind scripts/launch.sh (simulator, controller, reference and optionally the recorder as separate processes, one run, one JSON summary line).</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>hippo_sim</exec_depend>
  <exec_depend>hippo_controller</exec_depend>
  <exec_depend>hippo_estimation</exec_depend>
  <exec_depend>hippo_bag</exec_depend>
  <!-- the live node (launch.sh's live option) -->
  <exec_depend>hippo_viewer</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
