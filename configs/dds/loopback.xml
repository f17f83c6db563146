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
    <Internal>
      <!-- 1 MiB by default: a burst of poses from many sessions overflowed it while the receive
           thread waited for a core, and best-effort samples were lost (ariadne-linktest, soak). -->
      <SocketReceiveBufferSize min="4MiB"/>
    </Internal>
  </Domain>
</CycloneDDS>
