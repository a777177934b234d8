<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_bringup</name>
  <version>0.1.0</version>
  <description>APO bringup: the node graph as processes (apo launch), the bundled demonstration replayed through it (apo demo, with the bundled bags) and the graph benchmark.</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>apo_contacts</exec_depend>
  <exec_depend>apo_cspace</exec_depend>
  <exec_depend>apo_msgs_py</exec_depend>
  <!-- nodes it starts: tracker (apo_perception), executor (apo_execution) -->
  <exec_depend>apo_perception</exec_depend>
  <exec_depend>apo_execution</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
