<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- h2 has no route to the server. -->
<platform version="4.1">
  <zone id="world" routing="Full">
    <host id="server" speed="1Gf"/>
    <host id="h1" speed="1Gf"/>
    <host id="h2" speed="1Gf"/>
    <link id="l1" bandwidth="1MBps" latency="1ms"/>
    <route src="server" dst="h1"><link_ctn id="l1"/></route>
  </zone>
</platform>
