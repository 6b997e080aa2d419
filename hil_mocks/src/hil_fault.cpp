// Scheduled fault injection for teleassist-hil.
#include "teleassist/hil_mocks/hil_fault.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <utility>

#include "teleassist/drivers/can_error.hpp"

namespace teleassist::hil_mocks {
namespace {

constexpr std::array<std::pair<HilFaultKind, std::string_view>, 13> kNames{{
    {HilFaultKind::drive_fault, "drive-fault"},
    {HilFaultKind::following_error, "following-error"},
    {HilFaultKind::heartbeat_loss, "heartbeat-loss"},
    {HilFaultKind::drive_silence, "drive-silence"},
    {HilFaultKind::jr3_silence, "jr3-silence"},
    {HilFaultKind::jr3_reboot, "jr3-reboot"},
    {HilFaultKind::jr3_frozen, "jr3-frozen"},
    {HilFaultKind::bus_off, "bus-off"},
    {HilFaultKind::bus_restart, "bus-restart"},
    {HilFaultKind::error_passive, "error-passive"},
    {HilFaultKind::malformed, "malformed"},
    {HilFaultKind::jr3_resume, "jr3-resume"},
    {HilFaultKind::recover, "recover"},
}};

std::string kind_list() {
  std::string s;
  for (const auto& [k, n] : kNames) s += fmt::format("{}{}", s.empty() ? "" : ", ", n);
  return s;
}

}  // namespace

std::string_view to_string(HilFaultKind kind) noexcept {
  for (const auto& [k, n] : kNames) {
    if (k == kind) return n;
  }
  return "?";
}

std::optional<HilFault> parse_hil_fault(std::string_view text, std::string& expected) {
  const auto at = text.rfind('@');
  if (at == std::string_view::npos) {
    expected = fmt::format("expected KIND[:BUS]@SECONDS, got '{}' (no '@')", text);
    return std::nullopt;
  }
  std::string_view head = text.substr(0, at);
  const std::string_view time = text.substr(at + 1);
  HilFault f;
  if (const auto colon = head.find(':'); colon != std::string_view::npos) {
    f.bus = std::string(head.substr(colon + 1));
    head = head.substr(0, colon);
    if (f.bus.empty()) {
      expected = fmt::format("expected a bus name after ':', got '{}'", text);
      return std::nullopt;
    }
  }
  bool found = false;
  for (const auto& [k, n] : kNames) {
    if (n == head) {
      f.kind = k;
      found = true;
    }
  }
  if (!found) {
    expected = fmt::format("expected a fault kind ({}), got '{}'", kind_list(), head);
    return std::nullopt;
  }
  double t = 0.0;
  const auto* end = time.data() + time.size();
  const auto r = std::from_chars(time.data(), end, t);
  if (time.empty() || r.ec != std::errc{} || r.ptr != end || !std::isfinite(t) || t < 0.0) {
    expected = fmt::format("expected a time in seconds ≥ 0 after '@', got '{}'", time);
    return std::nullopt;
  }
  f.at_s = t;
  return f;
}

std::size_t apply_hil_fault(HilNodeHost& host, const HilFault& fault) noexcept {
  const bool all = fault.bus.empty();
  const std::size_t bus = all ? host.bus_count() : host.find_bus(fault.bus);
  if (!all && bus == host.bus_count()) return 0;
  const auto on_bus = [&](std::size_t b) { return all || b == bus; };
  std::size_t n = 0;
  switch (fault.kind) {
    case HilFaultKind::drive_fault:
    case HilFaultKind::heartbeat_loss:
    case HilFaultKind::drive_silence:
    case HilFaultKind::following_error:
      for (std::size_t i = 0; i < host.drive_count(); ++i) {
        if (!on_bus(host.drive_bus(i))) continue;
        auto& d = host.drive(i);
        if (fault.kind == HilFaultKind::drive_fault) d.inject_fault();
        if (fault.kind == HilFaultKind::heartbeat_loss) d.set_heartbeat_enabled(false);
        if (fault.kind == HilFaultKind::drive_silence) d.set_silent(true);
        if (fault.kind == HilFaultKind::following_error) d.inject_following_error();
        ++n;
      }
      break;
    case HilFaultKind::jr3_silence:
    case HilFaultKind::jr3_reboot:
    case HilFaultKind::jr3_frozen:
    case HilFaultKind::jr3_resume:
      for (std::size_t i = 0; i < host.jr3_count(); ++i) {
        if (!on_bus(host.jr3_bus(i))) continue;
        if (fault.kind == HilFaultKind::jr3_silence) host.jr3(i).set_silent(true);
        if (fault.kind == HilFaultKind::jr3_resume) {
          host.jr3(i).set_silent(false);
          host.jr3(i).set_frozen(false);
        }
        if (fault.kind == HilFaultKind::jr3_reboot) host.jr3(i).reboot();
        if (fault.kind == HilFaultKind::jr3_frozen) host.jr3(i).set_frozen(true);
        ++n;
      }
      break;
    case HilFaultKind::malformed:
      for (std::size_t i = 0; i < host.drive_count(); ++i) {
        if (!on_bus(host.drive_bus(i))) continue;
        host.drive(i).inject_malformed(MalformedFrame::short_tpdo1);
        ++n;
      }
      for (std::size_t i = 0; i < host.jr3_count(); ++i) {
        if (!on_bus(host.jr3_bus(i))) continue;
        host.jr3(i).inject_malformed_forces(1);
        ++n;
      }
      break;
    case HilFaultKind::bus_off:
    case HilFaultKind::bus_restart:
    case HilFaultKind::error_passive:
      for (std::size_t b = 0; b < host.bus_count(); ++b) {
        if (!on_bus(b)) continue;
        bool ok = false;
        if (fault.kind == HilFaultKind::bus_off) {
          ok = host.set_bus_state(b, drivers::CanBusState::bus_off);
        } else if (fault.kind == HilFaultKind::bus_restart) {
          ok = host.set_bus_state(b, drivers::CanBusState::error_active);
        } else {
          ok = host.inject_error_frame(
              b, drivers::make_can_state_frame(drivers::CanBusState::error_passive));
        }
        if (ok) ++n;
      }
      break;
    case HilFaultKind::recover:
      break;
  }
  return n;
}

}  // namespace teleassist::hil_mocks
