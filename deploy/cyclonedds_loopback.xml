<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 domain for Sintonia: the loopback interface only (multicast on lo works although
     lo has no MULTICAST flag), and a 2 s lease so Fast DDS peers notice a Cyclone process leaving. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
      <AllowMulticast>true</AllowMulticast>
    </General>
    <Discovery>
      <LeaseDuration>2s</LeaseDuration>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>
