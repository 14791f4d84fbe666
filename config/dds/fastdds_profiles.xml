<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles for the AMB HIL graph on one host (`amb-hil run` points
  FASTRTPS_DEFAULT_PROFILES_FILE here for its nodes unless that variable is already set, and
  while ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST; with `ros2 run`, export it yourself).

  Transports: shared memory, and UDP on the loopback interface only. Every socket a participant
  receives on is bound to 127.0.0.1, so nothing on another interface can discover or reach the
  graph (tests/test_dds_isolation.py). A rig spread over two hosts uses
  fastdds_network.xml instead (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET selects it).

  Writer heartbeat period 100 ms instead of Fast DDS's 3 s. A reliable reader acknowledges
  what it received only when a heartbeat asks for it, so with 3 s a node that ends waits up to
  3 s until its last messages (its final /diagnostics) count as delivered, and a lost sample is
  repaired by the protocol only after that long. Every other QoS of the graph's topics comes
  from the nodes (amb_ros.qos).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>amb_hil_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>amb_hil_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="amb_hil_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>amb_hil_shm</transport_id>
        <transport_id>amb_hil_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="amb_hil_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
