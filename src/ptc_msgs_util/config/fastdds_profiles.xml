<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS settings of the suite's nodes (selected by every suite node unless
  FASTRTPS_DEFAULT_PROFILES_FILE is set).  ROS QoS (reliability, history, durability) still
  comes from the nodes.  fastdds_localhost_profiles.xml is the same for
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.

  Transport: UDPv4 only, no shared memory.  Fast DDS's shared-memory transport guards each
  reader's port with a cross-process lock that waits by spinning (sched_yield).  A 1 kHz loop
  thread running SCHED_FIFO spins at real-time priority while the lock's holder, a normal
  thread of a reader process (a recorder, `ros2 topic echo`) on the same core, never gets the
  CPU back to release it: the publisher hangs for hundreds of milliseconds, or for good.
  Over UDP a publication is a sendto(): a slow or stalled reader only loses datagrams in its
  own socket buffer, which the reliable protocol repairs; it can never block the writer.

  Timing: a reliable reader that misses one sample holds back every later one until the
  writer's next heartbeat triggers the repair.  Fast DDS's default heartbeat period is 3 s: a
  1 kHz loop would starve for seconds and the robot would time out.  At 10 ms the repair
  comes within a few ticks.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ptc_udpv4</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ptc_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>ptc_udpv4</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="ptc_default_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>10000000</nanosec>
      </heartbeatPeriod>
      <nackResponseDelay>
        <sec>0</sec>
        <nanosec>0</nanosec>
      </nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="ptc_default_reader" is_default_profile="true">
    <times>
      <heartbeatResponseDelay>
        <sec>0</sec>
        <nanosec>0</nanosec>
      </heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
