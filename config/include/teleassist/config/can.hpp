#pragma once
// CAN buses and the devices on them [DESIGN §5]: which bus each JR3 sensor and each CiA 402
// drive is on, its node ID, and the protocol timing. Plain data, SI units; ranges are checked by
// the `can` section of the loader (section_can.cpp) and listed in docs/configuration.md.

#include <cstdint>
#include <string>
#include <vector>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

// The two devices of the teleoperator (DESIGN §1).
enum class DeviceRole { master, slave };
inline constexpr EnumName<DeviceRole> kDeviceRoleNames[] = {
    {DeviceRole::master, "master"},
    {DeviceRole::slave, "slave"},
};

struct CanBusParameters {
  std::string name;                    // referenced by jr3[].bus and drives[].bus; unique
  std::string uri;                     // socketcan:IFACE | shm:NAME | mem:NAME
  std::int64_t bitrate_bps = 1000000;  // nominal bit rate for the bit-time budget; [10k, 1M]
  std::int64_t data_bitrate_bps = 0;   // CAN FD data phase; 0 = classic CAN only
  int rx_queue_frames = 256;           // per-endpoint RX queue of the userspace bus; [8, 65536]
  int tx_queue_frames = 64;            // userspace bus TX backlog before send() says busy
  int socket_rcvbuf_bytes = 0;         // SocketCAN SO_RCVBUF; 0 = kernel default
  friend bool operator==(const CanBusParameters&, const CanBusParameters&) = default;
};

// How a JR3 streams (docs/jr3.md): START_SYNC (a pair per SYNC of the bus) or START_ASYNC (a
// pair every sample_period_s). The firmware answers every SYNC while acquisition runs, in async
// mode too, so a JR3 on a bus with a SYNC producer (drives) must use sync.
enum class Jr3Acquisition { sync, async };
inline constexpr EnumName<Jr3Acquisition> kJr3AcquisitionNames[] = {
    {Jr3Acquisition::sync, "sync"},
    {Jr3Acquisition::async, "async"},
};

// A JR3 force/torque sensor on the JR3 Mbed CAN firmware protocol (DESIGN §5 table).
struct Jr3Parameters {
  DeviceRole device = DeviceRole::master;
  std::string bus;
  int node_id = 0;  // 1–127, different from every drive on the same bus
  // The loader's default is sync on a bus with drives (their SYNC producer), async otherwise.
  Jr3Acquisition acquisition = Jr3Acquisition::async;
  double cutoff_hz = 100.0;        // firmware low-pass (sent in 0.01 Hz); (0, 655.35]
  double sample_period_s = 0.001;  // START_ASYNC period (sync: the SYNC period); 1 kHz default
  double ack_timeout_s = 0.1;      // per command during start-up
  double settle_s = 0.5;           // wait after start before zeroing
  int stale_cycles = 5;            // no fresh force/moment pair for this many cycles = stale
  // The sensor's full scales as its firmware reports them (uint16: N for fx fy fz, N·m for mx my
  // mz), for decoding captures that do not contain the GET_FS_* answers; empty = unknown (the
  // driver always queries them at start-up). Each empty or 3 values in [1, 65535].
  std::vector<int> full_scale_forces_n = {};
  std::vector<int> full_scale_moments_nm = {};
  friend bool operator==(const Jr3Parameters&, const Jr3Parameters&) = default;
};

// One CiA 402 drive (one joint) on CANopen.
struct DriveParameters {
  DeviceRole device = DeviceRole::master;
  int joint = 0;  // joint index in the device's kinematic chain (0-based)
  std::string bus;
  int node_id = 0;                    // 1–127, unique on its bus
  double counts_per_unit = 1.0e5;     // encoder counts per rad (revolute) or per m (prismatic)
  double heartbeat_period_s = 0.1;    // 0x1017 producer time the drive is configured with
  double heartbeat_timeout_s = 0.25;  // consumer: no heartbeat for this long = heartbeat loss
  double sdo_timeout_s = 0.1;         // per SDO transfer during configuration
  // NMT start → heartbeat "operational": CiA 301 sets no limit; a heartbeat still saying
  // otherwise this long after the start latches not_operational.
  double nmt_start_timeout_s = 1.0;
  int stale_cycles = 5;  // no TPDO for this many cycles = stale
  // Expected 0x1018 identity (CiA 301 §7.5.2.20: sub 1 vendor ID, 2 product code, 4 serial
  // number), read by SDO at start-up; a mismatch fails the drive's configuration (the wrong
  // arm on a bus, docs/can.md "Which drive is on which bus"). -1 = not checked; [0, 2^32 − 1].
  std::int64_t vendor_id = -1;
  std::int64_t product_code = -1;
  std::int64_t serial_number = -1;
  friend bool operator==(const DriveParameters&, const DriveParameters&) = default;
};

struct CanParameters {
  std::vector<CanBusParameters> buses;
  std::vector<Jr3Parameters> jr3;
  std::vector<DriveParameters> drives;
  // The controller's own CiA 301 heartbeat (COB-ID 0x700 + controller_node_id, NMT state
  // operational), sent on every bus with drives every heartbeat_producer_ms, so each drive's
  // heartbeat consumer (0x1016) sees the controller die (docs/can.md "Controller heartbeat").
  // controller_node_id [1, 127], no drive or JR3 may use it; heartbeat_producer_ms [10, 1000].
  int controller_node_id = 127;
  int heartbeat_producer_ms = 50;
  friend bool operator==(const CanParameters&, const CanParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(DeviceRole v) noexcept {
  return enum_name<DeviceRole>(kDeviceRoleNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(Jr3Acquisition v) noexcept {
  return enum_name<Jr3Acquisition>(kJr3AcquisitionNames, v);
}

}  // namespace teleassist::config
