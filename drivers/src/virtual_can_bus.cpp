// In-process userspace CAN bus: endpoint queues, filters, the bit-time budget, fault injection.
#include "teleassist/drivers/virtual_can_bus.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

#include "teleassist/drivers/can_bit_timing.hpp"
#include "teleassist/drivers/can_error.hpp"

namespace teleassist::drivers {

namespace {

bool frame_valid(const CanFrame& frame, bool fd) noexcept {
  if (frame.error()) return false;  // error frames are not sent by nodes; inject them
  if (frame.fd()) {
    if (!fd || frame.remote()) return false;
    constexpr std::uint8_t kFdLengths[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    return std::find(std::begin(kFdLengths), std::end(kFdLengths), frame.length) !=
           std::end(kFdLengths);
  }
  return frame.length <= kCanMaxClassicData;
}

CanBusState worse(CanBusState a, CanBusState b) noexcept {
  return static_cast<std::uint8_t>(a) > static_cast<std::uint8_t>(b) ? a : b;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// VirtualCanBus

VirtualCanBus::VirtualCanBus(std::string name, CanBusOptions options, CanClock& clock)
    : name_(std::move(name)), options_(options), clock_(&clock) {
  if (options_.bitrate_bps <= 0) {
    throw std::invalid_argument(
        fmt::format("CAN bus '{}': bitrate_bps must be > 0, got {}", name_, options_.bitrate_bps));
  }
  if (options_.budget_period_ns < 0) {
    throw std::invalid_argument(
        fmt::format("CAN bus '{}': budget_period_ns must be >= 0 (0 = no budget), got {}", name_,
                    options_.budget_period_ns));
  }
  if (options_.rx_queue_frames == 0 || options_.tx_queue_frames == 0) {
    throw std::invalid_argument(
        fmt::format("CAN bus '{}': rx_queue_frames and tx_queue_frames must be >= 1", name_));
  }
  ports_.reserve(kMaxEndpoints);
  pending_.resize(options_.tx_queue_frames);  // room for injected frames before any port
  load_period_.fill(-1);
}

VirtualCanBus::~VirtualCanBus() {
  for (auto* port : ports_) port->bus_ = nullptr;
}

std::unique_ptr<VirtualCanPort> VirtualCanBus::open_port(CanEndpointOptions options) {
  if (ports_.size() >= kMaxEndpoints) {
    throw std::length_error(
        fmt::format("CAN bus '{}': more than {} endpoints", name_, kMaxEndpoints));
  }
  std::unique_ptr<VirtualCanPort> port(new VirtualCanPort(*this, options));
  // Every endpoint may have tx_queue_frames delayed frames, plus the injector's share.
  std::vector<Pending> grown((ports_.size() + 2) * options_.tx_queue_frames);
  for (std::size_t i = 0; i < pending_count_; ++i) {
    grown[i] = pending_[(pending_head_ + i) % pending_.size()];
  }
  pending_ = std::move(grown);
  pending_head_ = 0;
  ports_.push_back(port.get());
  return port;
}

std::unique_ptr<VirtualCanPort> VirtualCanBus::open_shared_port(
    const std::shared_ptr<VirtualCanBus>& bus, CanEndpointOptions options) {
  auto port = bus->open_port(options);
  port->owner_ = bus;
  return port;
}

void VirtualCanBus::detach(VirtualCanPort* port) noexcept {
  ports_.erase(std::remove(ports_.begin(), ports_.end(), port), ports_.end());
  for (std::size_t i = 0; i < pending_count_; ++i) {
    Pending& p = pending_[(pending_head_ + i) % pending_.size()];
    if (p.sender == port) p.sender = nullptr;  // still on the wire; nobody to skip or notify
  }
}

void VirtualCanBus::deliver(const CanFrame& frame, const VirtualCanPort* sender,
                            std::int64_t t) noexcept {
  for (auto* port : ports_) {
    if (port == sender && !port->options_.receive_own) continue;
    if (!port->filters_.accepts(frame)) continue;
    port->push(frame, t);
  }
}

void VirtualCanBus::book_load(std::int64_t start_ns, std::int64_t wire_ns) noexcept {
  wire_time_ns_ += wire_ns;
  if (options_.budget_period_ns == 0) return;
  const std::int64_t p =
      floor_to_period(start_ns, options_.budget_period_ns) / options_.budget_period_ns;
  const auto i = static_cast<std::size_t>(p % static_cast<std::int64_t>(kLoadHistory));
  if (load_period_[i] != p) {
    load_period_[i] = p;
    load_wire_ns_[i] = 0;
  }
  load_wire_ns_[i] += wire_ns;
}

double VirtualCanBus::load(std::size_t periods) const noexcept {
  if (options_.budget_period_ns == 0 || periods == 0) return 0.0;
  periods = std::min(periods, kLoadHistory - 1);
  const std::int64_t now_period =
      floor_to_period(clock_->now_ns(), options_.budget_period_ns) / options_.budget_period_ns;
  std::int64_t used = 0;
  for (std::size_t k = 1; k <= periods; ++k) {
    const std::int64_t p = now_period - static_cast<std::int64_t>(k);
    const auto i = static_cast<std::size_t>(
        ((p % static_cast<std::int64_t>(kLoadHistory)) + static_cast<std::int64_t>(kLoadHistory)) %
        static_cast<std::int64_t>(kLoadHistory));
    if (load_period_[i] == p) used += load_wire_ns_[i];
  }
  return static_cast<double>(used) /
         (static_cast<double>(periods) * static_cast<double>(options_.budget_period_ns));
}

void VirtualCanBus::poll() noexcept {
  if (pending_count_ == 0) return;
  const std::int64_t now = clock_->now_ns();
  while (pending_count_ > 0) {
    Pending& p = pending_[pending_head_];
    if (p.visible_ns > now) break;
    deliver(p.frame, p.sender, p.visible_ns);
    if (p.sender != nullptr) --p.sender->tx_delayed_pending_;
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_count_;
  }
}

CanIo VirtualCanBus::transmit(const CanFrame& frame, VirtualCanPort* sender) noexcept {
  const std::int64_t now = clock_->now_ns();
  const std::int64_t wire =
      can_wire_time_ns(can_frame_bits(frame), options_.bitrate_bps, options_.data_bitrate_bps);
  if (options_.budget_period_ns == 0) {
    book_load(now, wire);
    ++tx_frames_;
    deliver(frame, sender, now);
    return CanIo::ok;
  }
  const CanBudgetPlacement place =
      can_budget_place(position_ns_, now, options_.budget_period_ns, wire);
  if (place.delayed) {
    const bool own_full =
        sender != nullptr && sender->tx_delayed_pending_ >= options_.tx_queue_frames;
    if (own_full || pending_count_ == pending_.size()) return CanIo::busy;
    pending_[(pending_head_ + pending_count_) % pending_.size()] =
        Pending{frame, place.visible_ns, sender};
    ++pending_count_;
    ++tx_delayed_;
    if (sender != nullptr) {
      ++sender->tx_delayed_pending_;
      ++sender->counters_.tx_delayed;
    }
  } else {
    deliver(frame, sender, now);
  }
  position_ns_ = place.end_ns;
  book_load(place.start_ns, wire);
  ++tx_frames_;
  return CanIo::ok;
}

CanIo VirtualCanBus::inject_frame(const CanFrame& frame) noexcept {
  poll();
  if (state_ == CanBusState::bus_off) return CanIo::bus_off;
  return transmit(frame, nullptr);
}

void VirtualCanBus::inject_error_frame(const CanFrame& frame) noexcept {
  poll();
  CanFrame f = frame;
  f.id |= kCanErrFlag;
  deliver(f, nullptr, clock_->now_ns());
}

void VirtualCanBus::set_state(CanBusState state) noexcept {
  poll();
  state_ = state;
  if (state == CanBusState::bus_off) {
    // The controller's queue is flushed: nothing waiting is ever sent (DESIGN §5: setpoints
    // queued before a bus-off are dropped, never replayed).
    for (std::size_t i = 0; i < pending_count_; ++i) {
      Pending& p = pending_[(pending_head_ + i) % pending_.size()];
      if (p.sender != nullptr) --p.sender->tx_delayed_pending_;
    }
    pending_count_ = 0;
    position_ns_ = 0;
  }
  deliver(make_can_state_frame(state), nullptr, clock_->now_ns());
}

// ---------------------------------------------------------------------------------------------
// VirtualCanPort

VirtualCanPort::VirtualCanPort(VirtualCanBus& bus, CanEndpointOptions options)
    : bus_(&bus),
      options_(options),
      uri_("mem:" + bus.name()),
      rx_(bus.options().rx_queue_frames) {}

VirtualCanPort::~VirtualCanPort() {
  if (bus_ != nullptr) bus_->detach(this);
}

void VirtualCanPort::push(const CanFrame& frame, std::int64_t t) noexcept {
  if (rx_count_ == rx_.size()) {
    ++counters_.rx_dropped;
    return;
  }
  CanFrame& slot = rx_[(rx_head_ + rx_count_) % rx_.size()];
  slot = frame;
  slot.timestamp_ns = t;
  ++rx_count_;
}

CanIo VirtualCanPort::send(const CanFrame& frame) noexcept {
  if (bus_ == nullptr) return CanIo::error;
  bus_->poll();
  if (!frame_valid(frame, fd_enabled())) return CanIo::invalid;
  if (state() == CanBusState::bus_off) return CanIo::bus_off;
  const CanIo io = bus_->transmit(frame, this);
  if (io == CanIo::ok) {
    ++counters_.tx_frames;
  } else if (io == CanIo::busy) {
    ++counters_.tx_busy;
  }
  return io;
}

CanIo VirtualCanPort::receive(CanFrame& frame) noexcept {
  if (bus_ == nullptr) return CanIo::error;
  bus_->poll();
  while (rx_count_ > 0) {
    const CanFrame& f = rx_[rx_head_];
    rx_head_ = (rx_head_ + 1) % rx_.size();
    --rx_count_;
    if (f.error()) {
      apply_can_error_frame(f, decoded_, counters_);
      continue;
    }
    frame = f;
    ++counters_.rx_frames;
    return CanIo::ok;
  }
  return CanIo::empty;
}

CanBusState VirtualCanPort::state() const noexcept {
  return bus_ == nullptr ? CanBusState::bus_off : worse(bus_->state(), decoded_);
}

bool VirtualCanPort::fd_enabled() const noexcept {
  return bus_ != nullptr && bus_->options().data_bitrate_bps > 0;
}

bool VirtualCanPort::set_filters(std::span<const CanFilter> filters, std::uint32_t error_mask) {
  filters_.assign(filters, error_mask);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Registry

std::shared_ptr<VirtualCanBus> virtual_can_bus(std::string_view name, const CanBusOptions& options,
                                               CanClock& clock) {
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<VirtualCanBus>, std::less<>> buses;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = buses.find(name);
  if (it != buses.end()) {
    if (auto bus = it->second.lock()) return bus;
  }
  auto bus = std::make_shared<VirtualCanBus>(std::string(name), options, clock);
  buses[std::string(name)] = bus;
  return bus;
}

}  // namespace teleassist::drivers
