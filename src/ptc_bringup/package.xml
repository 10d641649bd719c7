<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptc_bringup</name>
  <version>0.1.0</version>
  <description>The ptc command line: offline closed loop, demo launcher, bag analysis.</description>
  <maintainer email="engineering@ptc-robotics.example.com">PTC Robotics</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ptc_msgs_util</exec_depend>
  <exec_depend>ptc_controller</exec_depend>
  <exec_depend>ptc_baxter_sim</exec_depend>
  <exec_depend>ptc_trajectory</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- ptc sweep: the spec (YAML) and its figures; ray and pyarrow are pip only
       (docs/ros-nodes.md, "On a full ROS 2 Jazzy install") -->
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- ptc demo's live line and ptc sweep's progress -->
  <exec_depend>python3-tqdm</exec_depend>
  <!-- launch/pick_and_place.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
