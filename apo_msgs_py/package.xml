<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_msgs_py</name>
  <version>0.1.0</version>
  <description>APO ROS layer: the topic registry, message conversions, the contact_detector and path_modeler nodes (ROS wrappers of apo_contacts and apo_cspace) and the ROS tools (apo topic, node, bag).</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>apo_contacts</exec_depend>
  <exec_depend>apo_cspace</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- `import mcap`: rosdistro has no key of its own for it; mcap-ros2-support (pip) installs it -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
