<?xml version="1.0" encoding="UTF-8"?>
<!-- teleassist default DDS profile (DESIGN §6): everything stays on this host. Loopback
     interface only, no multicast, discovery by unicast to 127.0.0.1 (Cyclone probes the
     participant ports 0..MaxAutoParticipantIndex of each peer). Select it with ipc.dds.profile
     or CYCLONEDDS_URI=file://.../cyclonedds-loopback.xml for other tools (ddsperf, ros2). -->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <DontRoute>true</DontRoute>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
