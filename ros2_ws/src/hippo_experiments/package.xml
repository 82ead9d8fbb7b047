<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hippo_experiments</name>
  <version>0.1.0</version>
  <description>Headless (ROS-free) closed-loop runs of the hippo suite on the hippo_core loops: the paper's continuous-time reproduction, the sampled-data loop, sweeps and figures.</description>
  <maintainer email="hippo@example.org">hippo developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hippo_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
