<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles for the AMB HIL graph (`amb-hil run` points FASTRTPS_DEFAULT_PROFILES_FILE
  here for its nodes unless that variable is already set; with `ros2 run`, export it yourself).

  Writer heartbeat period 100 ms instead of Fast DDS's 3 s. A reliable reader acknowledges
  what it received only when a heartbeat asks for it, so with 3 s a node that ends waits up to
  3 s until its last messages (its final /diagnostics) count as delivered, and a lost sample is
  repaired by the protocol only after that long. Only the heartbeat is set here: every other
  QoS of the graph's topics comes from the nodes (amb_ros.qos).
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
