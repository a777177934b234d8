<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_contacts</name>
  <version>0.1.0</version>
  <description>APO geometry core: scene models, feature naming, contact detection and reduced contact sets (pure numpy/shapely, no ROS import), and the apo command line that the other packages extend.</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <!-- one exec_depend per third-party import of the code (rosdep keys of rosdistro's rosdep/python.yaml) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
