// The simgrid model's platform (simgrid_network_impl.hpp): the generated star, or a platform file
// checked before SimGrid parses it, for what SimGrid 3.32 would abort on later.
#include "network/simgrid_network_impl.hpp"

namespace fedrl {

void SimgridNetwork::Impl::build_star(const NetworkSpec& spec, int n, std::uint64_t seed) {
  auto* zone = sg4::create_star_zone("fedrl-star");
  server = zone->create_host("server", 1e9);
  auto* shared = zone->create_link("server-link", spec.server_bandwidth)
                     ->set_latency(spec.server_latency)
                     ->set_sharing_policy(sg4::Link::SharingPolicy::SHARED);
  zone->add_route(server->get_netpoint(), nullptr, nullptr, nullptr, {sg4::LinkInRoute(shared)},
                  true);
  std::vector<sg4::Link*> ups, downs;
  for (int i = 0; i < n; ++i) {
    const std::string name = fmt::format("agent-{}", i);
    auto* h = zone->create_host(name, 1e9);
    const LinkDraw u = draw_link(spec.latency[i], spec.link_bandwidth(i, true), seed, i, true);
    const LinkDraw d = draw_link(spec.latency[i], spec.link_bandwidth(i, false), seed, i, false);
    FEDRL_CHECK(u.bandwidth > 0 && d.bandwidth > 0);
    auto* up = zone->create_link(name + "-up", u.bandwidth)->set_latency(u.latency);
    auto* down = zone->create_link(name + "-down", d.bandwidth)->set_latency(d.latency);
    zone->add_route(h->get_netpoint(), nullptr, nullptr, nullptr, {sg4::LinkInRoute(up)}, false);
    zone->add_route(nullptr, h->get_netpoint(), nullptr, nullptr, {sg4::LinkInRoute(down)}, false);
    agents.push_back(h);
    ups.push_back(up);
    downs.push_back(down);
  }
  // Outage windows as state profiles: "date value" lines, 0 = off, 1 = on, no repetition.
  auto profile = [&](sg4::Link* l, auto&& covers) {
    std::vector<std::pair<Time, Time>> w;
    for (const Outage& o : outages)
      if (covers(o)) w.emplace_back(o.begin, o.end);
    if (w.empty()) return;
    std::sort(w.begin(), w.end());
    std::vector<std::pair<Time, Time>> merged;
    for (const auto& x : w)
      if (!merged.empty() && x.first <= merged.back().second)
        merged.back().second = std::max(merged.back().second, x.second);
      else
        merged.push_back(x);
    // Shortest round-trip decimals: SimGrid reads back exactly these dates.
    std::string text;
    for (const auto& [b, e] : merged)
      text += fmt::format("{} 0\n{} 1\n", to_seconds(b), to_seconds(e));
    l->set_state_profile(simgrid::kernel::profile::ProfileBuilder::from_string(
        l->get_name() + "-outages", text, -1));
  };
  profile(shared, [](const Outage& o) { return o.target == Outage::Target::kServer; });
  for (int i = 0; i < n; ++i) {
    profile(ups[i], [i](const Outage& o) {
      return o.target != Outage::Target::kServer && o.covers(i, true);
    });
    profile(downs[i], [i](const Outage& o) {
      return o.target != Outage::Target::kServer && o.covers(i, false);
    });
  }
  zone->seal();
}

void SimgridNetwork::Impl::load_file(const NetworkSpec& spec, int n) {
  const std::string& file = spec.platform;
  const std::vector<PlatformTag> tags = [&] {
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return scan_platform_tags(ss.str());
  }();
  auto refuse = [&](int line, const std::string& what) -> InputError {
    return InputError("network.platform: " + file + (line > 0 ? ":" + std::to_string(line) : "") +
                      ": " + what);
  };
  // What SimGrid would abort on while building the platform, and what fedrl does not model.
  std::map<std::string, int> link_line, host_state, link_state;
  for (const PlatformTag& t : tags) {
    const std::string id = t.attr("id");
    if (t.name == "link" || t.name == "backbone") {
      auto [it, fresh] = link_line.emplace(id, t.line);
      if (!fresh)
        throw refuse(t.line, "expected distinct link ids, found link \"" + id +
                                 "\" a second time (first at line " + std::to_string(it->second) +
                                 ")");
      if (!t.attr("state_file").empty()) link_state.emplace(id, t.line);
    }
    if ((t.name == "host" || t.name == "peer") && !t.attr("state_file").empty())
      host_state.emplace(id, t.line);
    if (t.name == "trace_connect" && t.attr("kind") == "HOST_AVAIL")
      host_state.emplace(t.attr("element"), t.line);
    if (t.name == "trace_connect" && t.attr("kind") == "LINK_AVAIL")
      throw refuse(t.line, "link \"" + t.attr("element") +
                               "\" has a state profile (trace_connect LINK_AVAIL), which SimGrid "
                               "3.32 cannot apply (it aborts: the link is sealed); fedrl refuses "
                               "link failures from platform files (put outages on the generated "
                               "star with network.outages)");
  }
  warn_config(tags, file);
  try {
    engine->load_platform(file);
  } catch (const std::exception& e) {
    throw InputError("network.platform: expected a SimGrid platform file, found " + file + " (" +
                     e.what() + ")");
  }
  auto host = [&](const std::string& name, const std::string& key) {
    sg4::Host* h = engine->host_by_name_or_null(name);
    if (h == nullptr)
      throw InputError(key + ": expected a host of " + file + ", found \"" + name + "\"");
    return h;
  };
  server = host(spec.server_host, "network.server_host");
  for (int i = 0; i < n; ++i) agents.push_back(host(spec.hosts[i], "network.hosts"));
  engine->seal_platform();  // routing tables (Floyd, Dijkstra, Vivaldi, ...) exist from here

  // Routes between the server and every agent's host, checked now rather than when a transfer
  // meets them (SimGrid aborts then).
  std::vector<const sg4::Host*> used = {server};  // in a fixed order, for the messages
  for (const sg4::Host* a : agents)
    if (std::find(used.begin(), used.end(), a) == used.end()) used.push_back(a);
  std::vector<sg4::NetZone*> zones = {engine->get_netzone_root()};
  for (std::size_t k = 0; k < zones.size(); ++k)
    for (sg4::NetZone* c : zones[k]->get_children()) zones.push_back(c);
  for (sg4::NetZone* z : zones) {
    // routing="None": SimGrid's EmptyZone (its class is not exported), whose routes between two
    // of its hosts abort. (A lone host is its zone's gateway and needs none.)
    if (std::string(typeid(*z->get_impl()).name()).find("EmptyZone") == std::string::npos) continue;
    const std::vector<sg4::Host*> in_zone = z->get_all_hosts();
    if (in_zone.size() < 2) continue;
    for (const sg4::Host* h : used)
      if (std::find(in_zone.begin(), in_zone.end(), h) != in_zone.end())
        throw refuse(0, "expected routes between the server and the agents' hosts, found host \"" +
                            h->get_name() + "\" in zone \"" + z->get_name() +
                            "\" with routing=\"None\", which routes nothing");
  }
  for (const sg4::Host* h : used) {
    auto it = host_state.find(h->get_name());
    if (it != host_state.end())
      throw refuse(it->second, "host \"" + h->get_name() +
                                   "\" has a state profile: fedrl does not model host failures "
                                   "(put outages on the generated star with network.outages)");
  }
  std::set<std::pair<const sg4::Host*, const sg4::Host*>> checked;
  for (int i = 0; i < n; ++i) {
    for (bool up : {true, false}) {
      const sg4::Host* from = up ? agents[i] : server;
      const sg4::Host* to = up ? server : agents[i];
      if (!checked.insert({from, to}).second) continue;
      std::vector<sg4::Link*> links;
      double latency = 0;
      from->route_to(to, links, &latency);
      const std::string between = "the route from \"" + from->get_name() + "\" to \"" +
                                  to->get_name() + "\" (agent " + std::to_string(i) + ")";
      if (links.empty() && !(latency > 0))
        throw refuse(0,
                     "expected a route from every agent's host to the server's and back, "
                     "found none from \"" +
                         from->get_name() + "\" to \"" + to->get_name() + "\" (agent " +
                         std::to_string(i) + ")");
      for (const sg4::Link* l : links) {
        auto line = link_line.find(l->get_name());
        const int at = line == link_line.end() ? 0 : line->second;
        if (!(l->get_bandwidth() > 0))
          throw refuse(at, "expected links of bandwidth > 0, found link \"" + l->get_name() +
                               "\" of bandwidth 0 on " + between);
        if (!(l->get_latency() >= 0))
          throw refuse(at, fmt::format("expected links of latency >= 0, found link \"{}\" of "
                                       "latency {:g} s on {}",
                                       l->get_name(), l->get_latency(), between));
        if (l->get_sharing_policy() == sg4::Link::SharingPolicy::WIFI)
          throw refuse(at, "link \"" + l->get_name() + "\" on " + between +
                               " is a WIFI link, which the simgrid model does not support");
        auto st = link_state.find(l->get_name());
        if (st != link_state.end())
          throw refuse(st->second, "link \"" + l->get_name() + "\" on " + between +
                                       " has a state profile: fedrl refuses link failures from "
                                       "platform files (put outages on the generated star "
                                       "with network.outages)");
      }
    }
  }
}

void SimgridNetwork::Impl::warn_config(const std::vector<PlatformTag>& tags,
                                       const std::string& file) {
  bool in_config = false;
  for (const PlatformTag& t : tags) {
    if (t.name == "config") in_config = true;
    if (t.name != "prop") {
      if (t.name != "config") in_config = false;
      continue;
    }
    if (!in_config) continue;
    const std::string key = t.attr("id");
    for (const auto& [k, v] : kFixedConfig)
      if (key == k && t.attr("value") != v)
        fmt::print(stderr,
                   "fedrl: warning: {}:{}: <config> {} = \"{}\" is overridden by the simgrid "
                   "model's {} (network/README.md)\n",
                   file, t.line, key, t.attr("value"), v);
  }
}

}  // namespace fedrl
