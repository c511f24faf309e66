<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 domain for Sintonia: the loopback interface only (multicast on lo works although
     lo has no MULTICAST flag), and a 2 s lease so Fast DDS peers notice a Cyclone process leaving.
     Multicast is for participant discovery (SPDP) only. With data multicast, Cyclone readers announce
     239.255.0.1:<data port>; a Fast DDS 2.9 writer with two such readers sends to that group, which it
     never opened as an output channel, and its statistics bookkeeping aborts the process
     (OutputTrafficManager.hpp:87 "it != collection_.end()"): a Fast tuner died so in mixed tests. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <LeaseDuration>2s</LeaseDuration>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>
