<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<!-- A SimGrid platform for scenarios/examples/simgrid-platform.toml: three edge hosts behind
     their own 100 MB/s links and one 1 MB/s WAN link to the server. -->
<platform version="4.1">
  <zone id="campus" routing="Full">
    <host id="server" speed="1Gf"/>
    <host id="edge-0" speed="1Gf"/>
    <host id="edge-1" speed="1Gf"/>
    <host id="edge-2" speed="1Gf"/>
    <link id="wan" bandwidth="1MBps" latency="5ms"/>
    <link id="edge-0-link" bandwidth="100MBps" latency="10ms"/>
    <link id="edge-1-link" bandwidth="100MBps" latency="10ms"/>
    <link id="edge-2-link" bandwidth="100MBps" latency="10ms"/>
    <route src="edge-0" dst="server"><link_ctn id="edge-0-link"/><link_ctn id="wan"/></route>
    <route src="edge-1" dst="server"><link_ctn id="edge-1-link"/><link_ctn id="wan"/></route>
    <route src="edge-2" dst="server"><link_ctn id="edge-2-link"/><link_ctn id="wan"/></route>
  </zone>
</platform>
