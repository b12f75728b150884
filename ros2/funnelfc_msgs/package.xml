<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>funnelfc_msgs</name>
  <version>0.1.0</version>
  <description>funnelfc's DDS types as ROS 2 messages: telemetry, status and commands of one vehicle, the same fields
    and wire layout as sim_host/dds/idl/funnelfc.idl.</description>
  <maintainer email="funnelfc@localhost">funnelfc</maintainer>
  <license>Unspecified</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
