<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for deploy/compose.yaml: one container per process on a Docker
  network without multicast. Discovery is by unicast to the peers named after the compose
  services; Docker's DNS resolves them. Each container runs one DDS process, so participant
  index 0 is normally free; a few more are allowed for tools started with `docker compose exec`.
  Mount it and set CYCLONEDDS_URI=file:///etc/cdpr/cyclonedds/compose.xml in every container.
-->
<CycloneDDS xmlns="https://cdds.io/config" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>4</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="sim"/>
        <Peer address="control"/>
        <Peer address="trajectory"/>
        <Peer address="estimation"/>
        <Peer address="safety"/>
        <Peer address="recorder"/>
        <Peer address="gateway"/>
      </Peers>
      <SPDPInterval>1s</SPDPInterval>
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
