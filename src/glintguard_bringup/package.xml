<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>glintguard_bringup</name>
  <version>0.1.0</version>
  <description>Launch file, parameter YAML and RViz configuration of the glintguard node suite.</description>
  <maintainer email="dev@glintguard.invalid">glintguard developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>glintguard_common</exec_depend>
  <exec_depend>glintguard_sim</exec_depend>
  <exec_depend>shadow_predictor</exec_depend>
  <exec_depend>dfaa_altitude</exec_depend>
  <exec_depend>ifds_planner</exec_depend>
  <exec_depend>sim_bridge</exec_depend>
  <exec_depend>rviz2</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>launch_testing</test_depend>
  <test_depend>launch_testing_ros</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
