<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS confined to this machine: loopback only, no multicast, the peer listed.
     Tests and CI use it (CYCLONEDDS_URI=file://.../configs/dds/loopback.xml); nothing leaves
     the machine. ParticipantIndex auto lets many participants share the host. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
