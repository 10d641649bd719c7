<?xml version="1.0" encoding="UTF-8"?>
<!--
  fastdds_profiles.xml for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (see that file for why
  UDP and why a 10 ms heartbeat).  rmw_fastrtps 8.4 (Jazzy) answers LOCALHOST by replacing the
  profile's transports with shared memory + UDP, so the suite's nodes implement LOCALHOST
  here instead and tell rcl SUBNET (ptc_msgs_util.ros.node_main): UDP bound to the loopback
  interface only, discovery by unicast to 127.0.0.1, no multicast.  Nothing leaves this
  machine, and every participant on it (a `ros2 topic echo` with LOCALHOST included) still
  discovers the nodes.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ptc_udpv4_loopback</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ptc_localhost_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <userTransports>
        <transport_id>ptc_udpv4_loopback</transport_id>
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
