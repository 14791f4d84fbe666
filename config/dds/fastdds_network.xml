<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles for an AMB HIL graph spread over hosts (`amb-hil run` uses this file when
  ROS_AUTOMATIC_DISCOVERY_RANGE is set to anything but LOCALHOST, unless
  FASTRTPS_DEFAULT_PROFILES_FILE is set): Fast DDS's own transports on every interface, and
  the 100 ms writer heartbeat of fastdds_profiles.xml (why: there).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="amb_hil_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
