<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- A link state profile by trace_connect (SimGrid 3.32 aborts on it: "once the Link is sealed"). -->
<platform version="4.1">
  <trace id="l2-off" periodicity="10.0">
0.0 1.0
0.05 0.0
2.0 1.0
  </trace>
  <zone id="world" routing="Full">
    <host id="server" speed="1Gf"/>
    <host id="h1" speed="1Gf"/>
    <host id="h2" speed="1Gf"/>
    <link id="l1" bandwidth="1MBps" latency="1ms"/>
    <link id="l2" bandwidth="1MBps" latency="1ms"/>
    <route src="server" dst="h1"><link_ctn id="l1"/></route>
    <route src="server" dst="h2"><link_ctn id="l2"/></route>
  </zone>
  <trace_connect kind="LINK_AVAIL" trace="l2-off" element="l2"/>
</platform>
