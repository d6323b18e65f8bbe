<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>semiactive_suspension</name>
  <version>0.1.0</version>
  <description>
    Semi-active suspension control in the loop: a quarter-car / finite-element
    double-wishbone plant with an MR damper and road inputs as a ROS 2 simulator node,
    damper controller nodes (passive, FEB, Mix-1-sensor, Skyhook, Groundhook, ADD,
    SH-ADD), an MCAP bag recorder and replay, and offline ride, handling, stress and
    fatigue analysis.
  </description>
  <maintainer email="maintainers@semiactive-suspension.invalid">Semi-active suspension maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>suspension_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Not in rosdep everywhere: installed by pip from requirements.txt (see README). -->
  <!-- mcap, mcap-ros2-support, rainflow -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
