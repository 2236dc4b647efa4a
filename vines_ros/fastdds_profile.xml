<?xml version="1.0" encoding="UTF-8"?>
<!-- Default Fast DDS profile of every vines process (loaded through
     FASTRTPS_DEFAULT_PROFILES_FILE by vines_ros/environment.py, which also sets
     ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT so that rmw_fastrtps applies this profile
     as it is; with LOCALHOST it would append its own UDPv4 transport on all interfaces and
     shared memory to the transports below). Measurements: docs/interfaces.md, "Network
     exposure".
     - Transport: UDPv4 on 127.0.0.1 only, and nothing else (no built-in transports, so no
       shared memory: nothing in /dev/shm to leak when a process is killed; no measurable
       cost for vines' small messages). Discovery goes to the initial peer 127.0.0.1 (the
       well-known ports of participant ids 0-31), never to multicast: explicit unicast
       locators stop Fast DDS from adding the default multicast ones.
     - Data sharing off, also when RMW_FASTRTPS_USE_QOS_FROM_XML=1 (it would put segments in
       /dev/shm for bounded types such as rosgraph_msgs/Clock).
     - Discovery: a 200 ms lease announcement, so that a dropped one-shot discovery reply is
       repeated quickly (without it about a third of cross-process starts take ~2.7 s).
     - Writers: a 50 ms heartbeat, so that the final acknowledgements at shutdown do not wait
       for the default 3 s heartbeat. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>vines_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="vines_participant" is_default_profile="true">
    <rtps>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
      </defaultUnicastLocatorList>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>5</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>200000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><sec>0</sec><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <userTransports><transport_id>vines_udp_loopback</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="vines_writer" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
  <data_reader profile_name="vines_reader" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
  </data_reader>
</profiles>
