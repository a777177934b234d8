<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_perception</name>
  <version>0.1.0</version>
  <description>APO observation: stereo demonstrations, the stereo/ICP tracker and the tracker node.</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>apo_contacts</exec_depend>
  <exec_depend>apo_cspace</exec_depend>
  <exec_depend>apo_msgs_py</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-open3d-pip</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
