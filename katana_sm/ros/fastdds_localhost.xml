<?xml version="1.0" encoding="UTF-8"?>
<!--
Copyright 2026 The katana_sm authors

Licensed under the Apache License, Version 2.0 (the "License");
you may not use this file except in compliance with the License.
You may obtain a copy of the License at

    http://www.apache.org/licenses/LICENSE-2.0

Unless required by applicable law or agreed to in writing, software
distributed under the License is distributed on an "AS IS" BASIS,
WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
See the License for the specific language governing permissions and
limitations under the License.

Fast DDS (2.14, ROS 2 Jazzy's rmw_fastrtps_cpp): every participant on loopback only.

Every process katana_sm starts on rclpy gets this file as FASTRTPS_DEFAULT_PROFILES_FILE
unless KATANA_SM_DDS_RANGE=subnet. By hand, for `ros2 run`:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>
Two transports replace the built-in ones (UDPv4 on every interface and shared memory):
a UDPv4 transport bound to 127.0.0.1, for discovery and for peers that have no shared
memory with us (another vendor, such as Cyclone DDS), and Fast DDS's shared-memory
transport, which sends nothing on any network and which Fast DDS prefers between two
of its participants on this host (a JointState round trip between two processes:
p50 1.00 ms against 1.14-1.24 ms on UDP alone, measured here). Discovery is unicast to
127.0.0.1, no multicast; user data goes to the locators each transport announces (no
default unicast list, which would pin user data to UDP).
maxInitialPeersRange: how many participants of one host and domain the initial peer
probes (Fast DDS's default, 4, leaves the fifth process of a graph undiscovered).
initialAnnouncements: 20 at 100 ms (Fast DDS's default: 5), so that processes of a
graph started together find each other in their first two seconds.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>katana_sm_loopback_udpv4</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>katana_sm_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="katana_sm_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>katana_sm_loopback_udpv4</transport_id>
          <transport_id>katana_sm_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- A participant that starts while its peers are still starting would
                 otherwise wait for the next periodic announcement (3 s) -->
            <initialAnnouncements>
              <count>20</count>
              <period>
                <nanosec>100000000</nanosec>
              </period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <!-- A reliable reader of another vendor (Cyclone DDS) that matches a writer which has
         published already waits for the writer's heartbeat before it delivers: Fast DDS's
         default period, 3 s, held a tracker's diagnostics back that long. -->
    <data_writer profile_name="katana_sm_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
