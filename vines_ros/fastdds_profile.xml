<?xml version="1.0" encoding="UTF-8"?>
<!-- Default Fast DDS profile of every vines process.
     - Transports are left to rmw_fastrtps: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST it
       replaces any transport given here by UDPv4 on 127.0.0.1 plus shared memory (measured:
       a UDP-only descriptor here still left SHM ports in /dev/shm).
     - Discovery: a 200 ms lease announcement, so that a dropped one-shot discovery reply is
       repeated quickly (without it about a third of cross-process starts take ~2.7 s).
     - Writers: a 50 ms heartbeat, so that the final acknowledgements at shutdown do not wait
       for the default 3 s heartbeat. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="vines_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>5</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>200000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><sec>0</sec><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="vines_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
