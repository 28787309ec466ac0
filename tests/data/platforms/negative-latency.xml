<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- A link of negative latency on h2's route (SimGrid 3.32 takes it and runs). -->
<platform version="4.1">
  <zone id="world" routing="Full">
    <host id="server" speed="1Gf"/>
    <host id="h1" speed="1Gf"/>
    <host id="h2" speed="1Gf"/>
    <link id="l1" bandwidth="1MBps" latency="1ms"/>
    <link id="l2" bandwidth="1MBps" latency="-5ms"/>
    <route src="server" dst="h1"><link_ctn id="l1"/></route>
    <route src="server" dst="h2"><link_ctn id="l2"/></route>
  </zone>
</platform>
