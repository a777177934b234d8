<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>apo_execution</name>
  <version>0.1.0</version>
  <description>APO execution: a simulated planar gantry (pybullet) that validates and runs the modeled path, and the executor node.</description>
  <maintainer email="apo@example.org">APO engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>apo_contacts</exec_depend>
  <exec_depend>apo_cspace</exec_depend>
  <exec_depend>apo_msgs_py</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <!-- `import ompl` (apo bench execution's planner comparison only): the pip wheel ompl==2.0.1;
       rosdistro's `ompl` key is the ROS C++ release (1.7), without these Python bindings -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>std_msgs</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
