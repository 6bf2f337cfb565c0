<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>balance_monitor</name>
  <version>0.1.0</version>
  <description>
    Online static-balance monitoring for multi-contact humanoids: contact wrench cones, the
    Chebyshev centre of the cones (CoM target and guaranteed CoM radius) and the
    static-equilibrium polygon with margins.
  </description>
  <maintainer email="balance-monitor@users.noreply.github.com">balance_monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every run-time dependency under its rosdep key (rosdistro: jazzy/distribution.yaml for
       ROS packages, rosdep/python.yaml for Python ones); docs/dependencies.md has the table. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- No system package in rosdistro: pip keys (rosdep installs them with pip). -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- KEYLESS (no rosdep key in rosdistro, not even a pip one; install them with pip as
       docs/dependencies.md says): daqp example-robot-data highspy osqp -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
