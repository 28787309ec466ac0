<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- Hosts in a zone with routing None: it routes nothing. -->
<platform version="4.1">
  <zone id="world" routing="None">
    <host id="server" speed="1Gf"/>
    <host id="h1" speed="1Gf"/>
    <host id="h2" speed="1Gf"/>
  </zone>
</platform>
