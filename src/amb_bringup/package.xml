<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amb_bringup</name>
  <version>0.1.0</version>
  <description>The amb-hil command: design, offline simulation, graph runs, recording, reports.</description>
  <maintainer email="dev@amb-hil.invalid">AMB HIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>amb_interfaces</exec_depend>
  <exec_depend>amb_core</exec_depend>
  <exec_depend>amb_ros</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- mcap and mcap-ros2-support have no rosdep key: pip install mcap mcap-ros2-support (README) -->
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
