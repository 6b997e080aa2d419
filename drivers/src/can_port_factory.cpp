// CanPort factory by URI scheme.
#include "teleassist/drivers/can_port_factory.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <string>

#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/drivers/socketcan_port.hpp"

namespace teleassist::drivers {

CanUri parse_can_uri(std::string_view uri, std::string_view bus_name) {
  const auto colon = uri.find(':');
  const auto bad = [&](std::string_view what) {
    return std::invalid_argument(
        fmt::format("CAN bus '{}': uri '{}' {}, expected socketcan:IFACE, shm:NAME or mem:NAME",
                    bus_name, uri, what));
  };
  if (colon == std::string_view::npos) throw bad("has no scheme");
  const std::string_view scheme = uri.substr(0, colon);
  const std::string_view name = uri.substr(colon + 1);
  CanUri out;
  if (scheme == "socketcan") {
    out.scheme = CanUriScheme::socketcan;
  } else if (scheme == "shm") {
    out.scheme = CanUriScheme::shm;
  } else if (scheme == "mem") {
    out.scheme = CanUriScheme::mem;
  } else {
    throw bad(fmt::format("has the unknown scheme '{}'", scheme));
  }
  if (name.empty()) throw bad("has an empty name");
  if (name.find('/') != std::string_view::npos) throw bad("has a '/' in the name");
  out.name = name;
  return out;
}

CanBusOptions can_bus_options(const config::CanBusParameters& bus, std::int64_t budget_period_ns) {
  CanBusOptions o;
  o.bitrate_bps = bus.bitrate_bps;
  o.data_bitrate_bps = bus.data_bitrate_bps;
  o.budget_period_ns = budget_period_ns;
  o.rx_queue_frames = static_cast<std::size_t>(bus.rx_queue_frames > 0 ? bus.rx_queue_frames : 1);
  o.tx_queue_frames = static_cast<std::size_t>(bus.tx_queue_frames > 0 ? bus.tx_queue_frames : 1);
  return o;
}

std::unique_ptr<CanPort> open_can_port(const config::CanBusParameters& bus, CanClock& clock,
                                       std::int64_t budget_period_ns) {
  const CanUri uri = parse_can_uri(bus.uri, bus.name);
  const CanBusOptions options = can_bus_options(bus, budget_period_ns);
  try {
    switch (uri.scheme) {
      case CanUriScheme::socketcan: {
        SocketCanOptions o;
        o.fd = bus.data_bitrate_bps > 0;
        o.rcvbuf_bytes = bus.socket_rcvbuf_bytes;
        // Drop, never replay: at most tx_queue_frames frames queued but not yet on the wire.
        o.tx_backlog_limit_frames = static_cast<std::uint32_t>(options.tx_queue_frames);
        o.bitrate_bps = static_cast<std::uint32_t>(bus.bitrate_bps);
        return std::make_unique<SocketCanPort>(uri.name, o);
      }
      case CanUriScheme::shm: {
        ShmCanOptions o;
        o.bus = options;
        return std::make_unique<ShmCanPort>(uri.name, o, clock);
      }
      case CanUriScheme::mem:
        return VirtualCanBus::open_shared_port(virtual_can_bus(uri.name, options, clock));
    }
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("CAN bus '{}': {}", bus.name, e.what()));
  }
  throw std::invalid_argument(fmt::format("CAN bus '{}': unsupported uri '{}'", bus.name, bus.uri));
}

}  // namespace teleassist::drivers
