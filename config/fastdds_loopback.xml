<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile that keeps all DDS traffic of scalf_energy_ros on this machine: the only
  network transport is UDPv4 restricted to the loopback interface (127.0.0.1), beside shared
  memory (which opens no socket). `make demo` and the tests set it through
  FASTDDS_DEFAULT_PROFILES_FILE; a deployment that must talk to other hosts does not use it
  (docs/security.md). Fast DDS 2.14 (ROS 2 Jazzy) syntax.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>scalf_udp_loopback</transport_id>
      <type>UDPv4</type>
      <!-- unicast discovery probes this many participant ports on 127.0.0.1 (default 4: a
           robot's nodes, a recorder and a few tools are more than that on one domain) -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>scalf_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="scalf_loopback_only" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>scalf_udp_loopback</transport_id>
        <transport_id>scalf_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
