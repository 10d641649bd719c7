<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS settings of the suite (set FASTRTPS_DEFAULT_PROFILES_FILE to this file; ptc demo
  and the tests do).  ROS QoS (reliability, history, durability) still comes from the nodes.

  Why: a reliable reader that misses one sample (a full shared-memory port) holds back every
  later sample until the writer's next heartbeat triggers the repair.  Fast DDS's default
  heartbeat period is 3 s: a 1 kHz loop would starve for seconds and the robot would time
  out.  At 10 ms the repair comes within a few ticks.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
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
