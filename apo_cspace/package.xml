<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_cspace</name>
  <version>0.1.0</version>
  <description>APO c-space core: c-obstacle features, selection, segmentation, intersections and the path model (pure numpy/shapely/matplotlib, no ROS import).</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>apo_contacts</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
