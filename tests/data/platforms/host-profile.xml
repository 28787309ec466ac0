<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- h2 fails from 1 s to 2 s (a host state profile). -->
<platform version="4.1">
  <trace id="h2-fails" periodicity="10.0">
0.0 1.0
1.0 0.0
2.0 1.0
  </trace>
  <zone id="world" routing="Full">
    <host id="server" speed="1Gf"/>
    <host id="h1" speed="1Gf"/>
    <host id="h2" speed="1Gf"/>
    <link id="l1" bandwidth="1MBps" latency="1ms"/>
    <route src="server" dst="h1"><link_ctn id="l1"/></route>
    <route src="server" dst="h2"><link_ctn id="l1"/></route>
  </zone>
  <trace_connect kind="HOST_AVAIL" trace="h2-fails" element="h2"/>
</platform>
