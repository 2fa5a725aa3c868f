<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for every process of a cell on ONE machine (deploy/run, the tests).

  - Loopback only, no multicast: nothing leaves the machine and no network is needed.
  - Discovery by unicast to 127.0.0.1: each process takes the first free participant index
    (ParticipantIndex=auto) and probes the ports of indices 0..MaxAutoParticipantIndex. 100 is
    room for several test cells of ~12 processes each sharing one domain; per domain the unicast
    ports stay inside the 250-port block of RTPS port mapping (7400 + 250 * domain + 10 + 2 * index).
  - The domain id comes from the process (command-line option "domain" or CDPR_DOMAIN), hence id="any".
  - Data stay on the loopback device, so a large maximum message size costs nothing and keeps
    the 8-cable samples in one datagram.
  Selected by services/runtime unless CYCLONEDDS_URI is set (see domain_config.hpp).
-->
<CycloneDDS xmlns="https://cdds.io/config" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- Re-announce often on loopback: a process that starts late is discovered within ~1 s
           even if its first announcements were sent before the others listened. -->
      <SPDPInterval>1s</SPDPInterval>
      <!-- Participant lease: a killed process is forgotten after 5 s (writer liveliness leases
           of ServiceStatus detect it much sooner, see qos_profiles.hpp). -->
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
