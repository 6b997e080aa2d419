#pragma once
// CANopen (CiA 301) frame codec and SDO client [DESIGN §5]: COB-IDs of the predefined
// connection set, NMT commands and states, heartbeat, SYNC, EMCY, SDO (expedited and segmented
// transfer, abort codes) and PDO payload helpers.
//
// Every encode/decode function here is RT-safe: noexcept, allocation-free, no exceptions. A
// decoder never trusts the frame: anything that does not match CiA 301 is reported as a
// `Malformed` reason instead of a value. Text functions return static strings.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers::canopen {

// ---- COB-IDs (CiA 301 predefined connection set) -------------------------------------------
inline constexpr std::uint32_t kCobNmt = 0x000;
inline constexpr std::uint32_t kCobSync = 0x080;
inline constexpr std::uint32_t kCobEmcyBase = 0x080;
inline constexpr std::uint32_t kCobSdoResponseBase = 0x580;  // server → client (TSDO)
inline constexpr std::uint32_t kCobSdoRequestBase = 0x600;   // client → server (RSDO)
inline constexpr std::uint32_t kCobHeartbeatBase = 0x700;
inline constexpr int kMinNodeId = 1;
inline constexpr int kMaxNodeId = 127;
inline constexpr int kPdoCount = 4;       // TPDO1–4, RPDO1–4
inline constexpr int kMaxPdoEntries = 8;  // mapping entries per PDO (64 bits of 8-bit objects)
// Bit 31 of a PDO COB-ID (0x1400/0x1800 sub 1): 1 = PDO does not exist (disabled).
inline constexpr std::uint32_t kPdoCobIdInvalid = 0x80000000U;

[[nodiscard]] constexpr std::uint32_t cob_emcy(int node) noexcept {
  return kCobEmcyBase + static_cast<std::uint32_t>(node);
}
// pdo = 1..4
[[nodiscard]] constexpr std::uint32_t cob_tpdo(int pdo, int node) noexcept {
  return 0x080U + 0x100U * static_cast<std::uint32_t>(pdo) + static_cast<std::uint32_t>(node);
}
[[nodiscard]] constexpr std::uint32_t cob_rpdo(int pdo, int node) noexcept {
  return 0x100U + 0x100U * static_cast<std::uint32_t>(pdo) + static_cast<std::uint32_t>(node);
}
[[nodiscard]] constexpr std::uint32_t cob_sdo_request(int node) noexcept {
  return kCobSdoRequestBase + static_cast<std::uint32_t>(node);
}
[[nodiscard]] constexpr std::uint32_t cob_sdo_response(int node) noexcept {
  return kCobSdoResponseBase + static_cast<std::uint32_t>(node);
}
[[nodiscard]] constexpr std::uint32_t cob_heartbeat(int node) noexcept {
  return kCobHeartbeatBase + static_cast<std::uint32_t>(node);
}

enum class FunctionCode : std::uint8_t {
  nmt,
  sync,
  emcy,
  tpdo,
  rpdo,
  sdo_response,
  sdo_request,
  heartbeat,
  unknown,  // e.g. 0x780+n, LSS, or an identifier outside the predefined set
};

// An 11-bit identifier split into function and node (pdo = 1..4 for PDOs, else 0).
struct CobId {
  FunctionCode function = FunctionCode::unknown;
  int node = 0;
  int pdo = 0;
};
[[nodiscard]] CobId classify_cob_id(std::uint32_t id11) noexcept;
[[nodiscard]] std::string_view to_string(FunctionCode f) noexcept;

// Why a frame could not be decoded.
enum class Malformed : std::uint8_t {
  none,
  wrong_length,
  remote_frame,
  extended_id,
  fd_frame,
  error_frame,
  wrong_identifier,  // the decoder was called with a frame of another function
  bad_nmt_command,   // NMT command specifier not in CiA 301
  bad_node_id,       // node id > 127 (or 0 where a node is required)
  bad_nmt_state,     // heartbeat state not 0x00/0x04/0x05/0x7F
  bad_sdo_command,   // command specifier not known (or block transfer)
  bad_sdo_size,      // size bits inconsistent (e.g. expedited n with 4 data bytes)
};
[[nodiscard]] std::string_view to_string(Malformed m) noexcept;

// Checks that `frame` is a classic 11-bit data frame with exactly `length` bytes (or at least
// `min_length` … `max_length`). RT-safe.
[[nodiscard]] Malformed check_classic(const CanFrame& frame, std::uint8_t min_length,
                                      std::uint8_t max_length) noexcept;

// ---- NMT -----------------------------------------------------------------------------------
enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
[[nodiscard]] std::string_view to_string(NmtCommand c) noexcept;
// Heartbeat/boot-up state byte (CiA 301 §7.2.8.3.2.2). `unknown` = no heartbeat seen yet.
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
  unknown = 0xFF,
};
[[nodiscard]] std::string_view to_string(NmtState s) noexcept;

struct NmtMessage {
  NmtCommand command = NmtCommand::start;
  int node = 0;  // 0 = all nodes
  Malformed error = Malformed::none;
};
// node 0 addresses every node.
[[nodiscard]] CanFrame encode_nmt(NmtCommand command, int node) noexcept;
[[nodiscard]] NmtMessage decode_nmt(const CanFrame& frame) noexcept;

// ---- Heartbeat -----------------------------------------------------------------------------
struct HeartbeatMessage {
  int node = 0;
  NmtState state = NmtState::unknown;
  Malformed error = Malformed::none;
};
[[nodiscard]] CanFrame encode_heartbeat(int node, NmtState state) noexcept;
[[nodiscard]] HeartbeatMessage decode_heartbeat(const CanFrame& frame) noexcept;

// ---- SYNC ----------------------------------------------------------------------------------
struct SyncMessage {
  bool has_counter = false;  // CiA 301: optional 1-byte counter (1..240)
  std::uint8_t counter = 0;
  Malformed error = Malformed::none;
};
[[nodiscard]] CanFrame encode_sync() noexcept;
[[nodiscard]] SyncMessage decode_sync(const CanFrame& frame) noexcept;

// ---- EMCY ----------------------------------------------------------------------------------
struct EmcyMessage {
  int node = 0;
  std::uint16_t error_code = 0;     // 0x0000 = error reset / no error
  std::uint8_t error_register = 0;  // object 0x1001
  std::array<std::uint8_t, 5> vendor{};
  Malformed error = Malformed::none;
};
[[nodiscard]] CanFrame encode_emcy(int node, std::uint16_t error_code, std::uint8_t error_register,
                                   std::span<const std::uint8_t> vendor = {}) noexcept;
[[nodiscard]] EmcyMessage decode_emcy(const CanFrame& frame) noexcept;
// The class of an emergency error code (CiA 301 Table 21 and the CiA 402 additions), e.g.
// 0x2310 → "current, device output side".
[[nodiscard]] std::string_view emcy_code_text(std::uint16_t error_code) noexcept;
// Bits of the error register 0x1001: bit 0 generic … bit 7 manufacturer specific.
[[nodiscard]] std::string_view error_register_bit_text(int bit) noexcept;

// ---- SDO -----------------------------------------------------------------------------------
// The five transfer services used here. The command specifier numbers differ between the
// request (ccs) and response (scs) direction; encode/decode take care of that.
enum class SdoService : std::uint8_t {
  initiate_download,
  download_segment,
  initiate_upload,
  upload_segment,
  abort,
};
[[nodiscard]] std::string_view to_string(SdoService s) noexcept;

inline constexpr std::uint8_t kSdoSegmentBytes = 7;
inline constexpr std::uint8_t kSdoExpeditedBytes = 4;

// One SDO frame (request or response), all fields decoded. Which fields are meaningful depends
// on `service`:
//  initiate_*: index, sub_index, expedited, size_indicated, size (segmented: total bytes;
//              expedited: data_length), data[0..data_length) for expedited transfers;
//  *_segment: toggle, last (c bit), data[0..data_length);
//  abort: index, sub_index, abort_code.
struct SdoMessage {
  SdoService service = SdoService::abort;
  std::uint16_t index = 0;
  std::uint8_t sub_index = 0;
  bool expedited = false;
  bool size_indicated = false;
  bool toggle = false;
  bool last = false;
  std::uint32_t size = 0;
  std::uint8_t data_length = 0;
  std::array<std::uint8_t, kSdoSegmentBytes> data{};
  std::uint32_t abort_code = 0;
  Malformed error = Malformed::none;
};

// Builders for the SDO messages (fill the fields that matter for each service).
[[nodiscard]] SdoMessage sdo_initiate_download_expedited(
    std::uint16_t index, std::uint8_t sub, std::span<const std::uint8_t> data) noexcept;
[[nodiscard]] SdoMessage sdo_initiate_download_segmented(std::uint16_t index, std::uint8_t sub,
                                                         std::uint32_t size) noexcept;
[[nodiscard]] SdoMessage sdo_initiate_upload(std::uint16_t index, std::uint8_t sub) noexcept;
[[nodiscard]] SdoMessage sdo_segment(SdoService service, bool toggle,
                                     std::span<const std::uint8_t> data, bool last) noexcept;
[[nodiscard]] SdoMessage sdo_abort(std::uint16_t index, std::uint8_t sub,
                                   std::uint32_t abort_code) noexcept;
// Response to an initiate download / a download segment / an initiate upload request.
[[nodiscard]] SdoMessage sdo_initiate_download_response(std::uint16_t index,
                                                        std::uint8_t sub) noexcept;
[[nodiscard]] SdoMessage sdo_initiate_upload_response(std::uint16_t index, std::uint8_t sub,
                                                      std::span<const std::uint8_t> data,
                                                      std::uint32_t total_size) noexcept;

// Client → server (COB-ID 0x600+n) and server → client (0x580+n). Always 8 bytes (CiA 301).
[[nodiscard]] CanFrame encode_sdo_request(int node, const SdoMessage& m) noexcept;
[[nodiscard]] CanFrame encode_sdo_response(int node, const SdoMessage& m) noexcept;
[[nodiscard]] SdoMessage decode_sdo_request(const CanFrame& frame) noexcept;
[[nodiscard]] SdoMessage decode_sdo_response(const CanFrame& frame) noexcept;

// Abort codes (CiA 301 Table 22).
namespace sdo_abort_code {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kBadCommand = 0x05040001;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kCannotMap = 0x06040041;
inline constexpr std::uint32_t kPdoLength = 0x06040042;
inline constexpr std::uint32_t kIncompatibleParameter = 0x06040043;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kNoSubIndex = 0x06090011;
inline constexpr std::uint32_t kValueRange = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kGeneral = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kCannotStoreLocal = 0x08000021;
inline constexpr std::uint32_t kCannotStoreState = 0x08000022;
}  // namespace sdo_abort_code
// CiA 301 text of an abort code; "unknown abort code" for codes outside the table.
[[nodiscard]] std::string_view sdo_abort_text(std::uint32_t abort_code) noexcept;

// ---- Little-endian helpers for PDO and SDO payloads ----------------------------------------
[[nodiscard]] constexpr std::uint32_t read_le(std::span<const std::uint8_t> b) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = b.size(); i-- > 0;) v = (v << 8U) | b[i];
  return v;
}
constexpr void write_le(std::uint32_t v, std::span<std::uint8_t> out) noexcept {
  for (auto& byte : out) {
    byte = static_cast<std::uint8_t>(v & 0xFFU);
    v >>= 8U;
  }
}

// ---- PDO mapping ---------------------------------------------------------------------------
// One mapping entry of 0x1600+k / 0x1A00+k: index << 16 | sub << 8 | length in bits.
struct PdoMapEntry {
  std::uint16_t index = 0;
  std::uint8_t sub_index = 0;
  std::uint8_t bits = 0;
  [[nodiscard]] constexpr std::uint32_t encoded() const noexcept {
    return (std::uint32_t{index} << 16U) | (std::uint32_t{sub_index} << 8U) | bits;
  }
  [[nodiscard]] static constexpr PdoMapEntry decode(std::uint32_t v) noexcept {
    return {static_cast<std::uint16_t>(v >> 16U), static_cast<std::uint8_t>((v >> 8U) & 0xFFU),
            static_cast<std::uint8_t>(v & 0xFFU)};
  }
  friend constexpr bool operator==(const PdoMapEntry&, const PdoMapEntry&) = default;
};
struct PdoMapping {
  int count = 0;  // sub-index 0
  std::array<PdoMapEntry, kMaxPdoEntries> entries{};
  // Payload length in bytes (sum of the entries' bits / 8, rounded up).
  [[nodiscard]] constexpr int length_bytes() const noexcept {
    int bits = 0;
    for (int i = 0; i < count && i < kMaxPdoEntries; ++i) {
      bits += entries[static_cast<std::size_t>(i)].bits;
    }
    return (bits + 7) / 8;
  }
};

// ---- SDO client ----------------------------------------------------------------------------
// One SDO transfer at a time, driven cycle by cycle (never blocks): start_download() or
// start_upload(), then on_response() for every SDO response frame of the node and on_cycle()
// once per cycle (sends the pending request, checks the timeout). Values up to 4 bytes go
// expedited, longer ones segmented (toggle bit alternating from 0, 7 bytes per segment).
// RT-safe after construction; buffers are fixed (kSdoClientBuffer bytes).
inline constexpr std::size_t kSdoClientBuffer = 64;

enum class SdoTransferState : std::uint8_t { idle, busy, done, aborted, timed_out };
[[nodiscard]] std::string_view to_string(SdoTransferState s) noexcept;

struct SdoClientCounters {
  std::uint64_t transfers = 0;
  std::uint64_t aborts_received = 0;
  std::uint64_t aborts_sent = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t unexpected = 0;  // responses that fit no transfer in progress
  std::uint64_t malformed = 0;
  std::uint64_t tx_retries = 0;  // port busy: the request is resent next cycle
};

class SdoClient {
 public:
  SdoClient(int node, std::int64_t timeout_ns) noexcept : node_(node), timeout_ns_(timeout_ns) {}

  // Start a transfer; false when one is busy or the data does not fit.
  bool start_download(std::uint16_t index, std::uint8_t sub,
                      std::span<const std::uint8_t> data) noexcept;
  // With `truncate`, an upload longer than kSdoClientBuffer keeps its first bytes and completes
  // (truncated() is set) instead of being aborted with 0x05040005 (for informative objects
  // such as the 0x1008 device name, which real drives make longer than any fixed buffer).
  bool start_upload(std::uint16_t index, std::uint8_t sub, bool truncate = false) noexcept;
  // A frame from COB-ID 0x580+node.
  void on_response(const CanFrame& frame, std::int64_t now_ns) noexcept;
  // Sends the pending request (if any) and enforces the timeout (abort 0x05040000 sent).
  void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept;
  // Back to idle (after done/aborted/timed_out has been read).
  void reset() noexcept;

  [[nodiscard]] SdoTransferState state() const noexcept { return state_; }
  [[nodiscard]] std::uint16_t index() const noexcept { return index_; }
  [[nodiscard]] std::uint8_t sub_index() const noexcept { return sub_; }
  // Abort code of the failed transfer (received from the server or sent by us).
  [[nodiscard]] std::uint32_t abort_code() const noexcept { return abort_code_; }
  // Whether the abort came from the server (false: the client aborted, e.g. timeout/toggle).
  [[nodiscard]] bool aborted_by_server() const noexcept { return aborted_by_server_; }
  // Upload result.
  [[nodiscard]] std::span<const std::uint8_t> data() const noexcept {
    return {buffer_.data(), length_};
  }
  // Whether the server indicated the size of the upload. An expedited upload without it
  // (e = 1, s = 0, CiA 301 §7.2.4.3.6) gives 4 data bytes of which the object's type says how
  // many are the value.
  [[nodiscard]] bool size_indicated() const noexcept { return size_indicated_; }
  // Whether a truncating upload dropped bytes beyond the buffer.
  [[nodiscard]] bool truncated() const noexcept { return truncated_; }
  [[nodiscard]] const SdoClientCounters& counters() const noexcept { return counters_; }

 private:
  void queue(const SdoMessage& m, std::int64_t now_ns) noexcept;
  void fail(std::uint32_t code) noexcept;  // send abort and finish
  void next_download_segment() noexcept;

  enum class Step : std::uint8_t {
    none,
    download_initiate,
    download_segment,
    upload_initiate,
    upload_segment,
  };
  int node_;
  std::int64_t timeout_ns_;
  SdoTransferState state_ = SdoTransferState::idle;
  Step step_ = Step::none;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  bool toggle_ = false;
  bool segment_last_ = false;
  std::array<std::uint8_t, kSdoClientBuffer> buffer_{};
  std::size_t length_ = 0;    // download: total; upload: received so far
  std::size_t offset_ = 0;    // download: bytes already sent
  std::size_t expected_ = 0;  // upload: announced size (0 = not indicated)
  std::size_t received_ = 0;  // upload: bytes received, kept or not
  bool size_indicated_ = false;
  bool truncate_ = false;
  bool truncated_ = false;
  bool has_pending_ = false;
  bool started_ = false;  // timer runs from the first send
  CanFrame pending_{};
  std::int64_t deadline_ns_ = 0;
  std::uint32_t abort_code_ = 0;
  bool aborted_by_server_ = false;
  SdoClientCounters counters_;
};

}  // namespace teleassist::drivers::canopen
