#pragma once
// Messages between the RT process and the classifier service [DESIGN §6]. Every record is
// trivially copyable and of fixed size, so it can live in a shared-memory ring or a mailbox
// and be copied with memcpy; units are in the member names (timestamps are CLOCK_MONOTONIC ns
// of the RT host unless the name says otherwise).

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace teleassist::ipc {

// Task ids T1–T4 [AGR §2.1]; the values equal teleassist::classifier::Task (checked in the tests,
// ipc sits below classifier_service and cannot include it).
enum class TaskId : std::uint8_t { idle = 0, transportation = 1, positioning = 2, carrying = 3 };
inline constexpr std::size_t kTaskCount = 4;
// Assistance ids (none + one per constrained task) [THMS §V-C]; equal classifier::Assistance
// without `any`, which names a classifier, never an active assistance.
enum class AssistanceId : std::uint8_t {
  none = 0,
  transportation = 1,
  positioning = 2,
  carrying = 3
};
inline constexpr std::size_t kAssistanceCount = 4;
// Label value in a SignalSampleRecord when no valid label is active.
inline constexpr std::uint8_t kNoLabel = 0xFF;

// D ≤ 4 feature signals (DESIGN §3.4), G ≤ 16 subranges (config range), so ≤ 15 thresholds each.
inline constexpr std::size_t kMaxSignals = 4;
inline constexpr std::size_t kMaxThresholdsPerSignal = 15;

// One feature event (a new CFN symbol, THMS eq. 3), RT → classifier through the event ring.
struct FeatureEventRecord {
  std::uint64_t sequence = 0;          // per RT run, +1 per event, starts at 0
  std::int64_t timestamp_ns = 0;       // sample time of the event
  std::uint32_t symbol = 0;            // CFN symbol, < 2^kMaxSymbolBits
  std::uint8_t active_assistance = 0;  // AssistanceId when the event happened
  std::uint8_t signal_count = 0;       // D, ≤ kMaxSignals
  std::uint8_t reserved[2] = {};
  std::array<double, kMaxSignals> signal_values{};  // signal units (N, m, m/s), first D valid
};

// One 1 kHz sample of the feature signals, RT → classifier (threshold adaptation, THMS eq. 7–8).
struct SignalSampleRecord {
  std::uint64_t sequence = 0;  // per RT run, +1 per sample
  std::int64_t timestamp_ns = 0;
  std::array<double, kMaxSignals> signal_values{};
  std::uint8_t signal_count = 0;
  std::uint8_t active_assistance = 0;     // AssistanceId
  std::uint8_t current_label = kNoLabel;  // TaskId of the accepted label, or kNoLabel
  std::uint8_t reserved[5] = {};
};

// What a TaskLabel answers: a feature event (a new ranking after a symbol, THMS §IV-C), or a
// signal sample (the ranking in force republished while no symbol arrives: THMS §IV-B2 and AGR
// §2.4 keep the last result until the next symbol, and the republish shows the RT side that the
// classifier is alive and reading the stream; docs/ipc.md "Label validity").
enum class LabelSource : std::uint8_t { feature_event = 0, signal_sample = 1 };

// Classifier → RT: the ranking of the four tasks after one event [THMS §IV-C], or the same
// ranking republished against the newest signal sample (LabelSource::signal_sample).
struct TaskLabel {
  // Identifies one run of the classifier (chosen at its start, never 0). The sequence number
  // restarts with a new instance; LabelGate uses the instance to tell a restart from a replay.
  std::uint64_t classifier_instance = 0;
  std::uint64_t sequence = 0;  // per instance, strictly increasing
  // The epoch of the event stream the source event came from (EventStreamWriter::epoch(), or the
  // DDS forwarder's): the RT side refuses a label of another run (LabelGate wrong_epoch).
  std::uint64_t source_epoch = 0;
  // The record it answers (RT clock): a FeatureEventRecord's sequence and timestamp_ns, or with
  // source_kind signal_sample a SignalSampleRecord's. Freshness is measured from this timestamp.
  std::uint64_t source_event_sequence = 0;
  std::int64_t source_event_timestamp_ns = 0;
  std::int64_t publish_timestamp_ns = 0;           // classifier host clock, informational
  std::array<std::uint8_t, kTaskCount> ranking{};  // TaskId, best first; a permutation
  std::uint8_t source_kind = 0;                    // LabelSource
  std::uint8_t reserved[3] = {};
  std::array<double, kTaskCount> scores{};  // per TaskId (index = id), log P per symbol

  [[nodiscard]] constexpr TaskId best() const noexcept { return static_cast<TaskId>(ranking[0]); }
};

// Bits of ThresholdUpdate::agreement_present: which of the model file's agreement thresholds
// [AGR §2.5] the update carries.
inline constexpr std::uint8_t kAgreementTransportation = 1U << 0U;
inline constexpr std::uint8_t kAgreementPositioning = 1U << 1U;
inline constexpr std::uint8_t kAgreementCarrying = 1U << 2U;
inline constexpr std::uint8_t kAgreementAll =
    kAgreementTransportation | kAgreementPositioning | kAgreementCarrying;

// Classifier → RT: adapted thresholds th_g(d) (THMS eq. 7–8), applied between samples, and the
// model file's agreement thresholds DT (AGR eq. 2, §2.5). signal_count = thresholds_per_signal
// = 0: no feature thresholds, only the agreement thresholds (a model file without features).
struct ThresholdUpdate {
  std::uint64_t sequence = 0;
  std::int64_t publish_timestamp_ns = 0;
  std::uint8_t signal_count = 0;           // D, ≤ kMaxSignals
  std::uint8_t thresholds_per_signal = 0;  // G − 1, ≤ kMaxThresholdsPerSignal
  std::uint8_t has_hysteresis = 0;         // 1: apply `hysteresis` with the thresholds
  std::uint8_t agreement_present = 0;      // kAgreement* bits: the DT below to apply
  std::uint8_t reserved[4] = {};
  std::array<std::array<double, kMaxThresholdsPerSignal>, kMaxSignals> thresholds{};
  // δ_d per signal (THMS eq. 1–2), the trained values of the model file: the RT quantiser must
  // use the hysteresis the HMMs were trained with.
  std::array<double, kMaxSignals> hysteresis{};
  // DT of the transportation and positioning criteria (on their configured axes) and of the
  // carrying criterion per axis x, y, z; each > 0 and finite when its bit is set.
  double agreement_transportation_force_n = 0.0;
  double agreement_positioning_force_n = 0.0;
  std::array<double, 3> agreement_carrying_acceleration_m_per_s2{};
};

// Supervisor / operator console → RT.
struct OperatorInput {
  std::uint64_t sequence = 0;
  std::uint8_t deadman_pressed = 0;  // 1 = pressed (motion allowed)
  std::uint8_t gripper_closed = 0;   // 1 = close
  std::uint8_t estop_pressed = 0;    // 1 = emergency stop
  // The operator's "joystick" ground truth [AGR §3.2]: the TaskId the operator says they are
  // doing, kNoLabel when no one says. Only recorded, never used for control.
  std::uint8_t ground_truth_task = kNoLabel;
  std::uint8_t reserved[4] = {};
  // Monotonic count of recovery requests: a mailbox keeps only the latest value, so a request is
  // an increment (never lost between two reads) rather than a level.
  std::uint64_t recovery_requests = 0;
  // Identifies one run of the publishing console (chosen at its start, never 0). The recovery
  // counter is compared only within one instance: a restarted console (counter back to 0) or a
  // second publisher changes the instance, which re-baselines the counter and requests nothing.
  std::uint64_t console_instance = 0;
};

// RT → supervisor: a status snapshot, published at ipc.dds.status_rate_hz by a non-RT thread.
// Buses whose error state RtStatus carries (the robot has 14).
inline constexpr std::size_t kStatusBuses = 16;

struct RtStatus {
  std::uint64_t sequence = 0;
  std::int64_t timestamp_ns = 0;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  std::int64_t max_cycle_time_ns = 0;
  std::uint64_t events_dropped = 0;
  std::uint64_t samples_dropped = 0;
  std::uint64_t labels_accepted = 0;
  std::uint64_t labels_rejected = 0;
  std::uint8_t safe_stop_latched = 0;
  std::uint8_t label_valid = 0;
  std::uint8_t active_task = kNoLabel;  // TaskId or kNoLabel
  std::uint8_t active_assistance = 0;   // AssistanceId
  std::uint8_t reserved[4] = {};
  // The latest latched stop (rt_core::SafeStopRecord; all zero before the first stop): its
  // first cause (one rt_core::SafetyCause bit, 0 = none), every cause of the latching cycle,
  // every cause seen since, the latching cycle and the index of the element that raised it.
  std::uint32_t first_stop_cause = 0;
  std::uint32_t stop_causes_at_latch = 0;
  std::uint32_t stop_causes_seen = 0;
  std::uint64_t stop_cycle = 0;
  std::uint64_t stop_cause_index = 0;
  std::uint8_t safety_state = 0;  // rt_core::SafetyState: running 0, stopping 1, stopped 2
  // The last recovery decision (rt_core::RecoveryStatus): RecoveryResult value, the causes that
  // refused it, the cycle it was decided in.
  std::uint8_t recovery_result = 0;
  std::uint32_t recovery_blocking_causes = 0;
  std::uint64_t recovery_cycle = 0;
  std::uint16_t drives_enabled = 0;             // drives that reached operation enabled
  std::uint16_t drives_configured = 0;          // can.drives entries
  double agreement_dc = 0.0;                    // DC of the active assistance (0/1), NaN when none
  std::uint8_t agreement_mode = 0;              // correction state machine: normal 0, correction 1
  std::int64_t max_wakeup_latency_ns = 0;       // largest wake-up latency since the previous status
  std::uint8_t operator_input_lease_valid = 0;  // the accepted console's input is within its lease
  std::uint64_t operator_input_rejected = 0;    // OperatorInput samples from a foreign writer
  std::uint64_t console_instance = 0;           // the accepted console's instance, 0 = none
  // Per CAN bus (can.buses order, the first kStatusBuses): the controller's error state
  // (drivers::CanBusState: error-active 0, error-warning 1, error-passive 2, bus-off 3) and its
  // transmit/receive error counters TEC/REC as the last error frame reported them
  // (linux/can/error.h CAN_ERR_CNT: data[6], data[7]; ISO 11898-1 §12.1.4).
  std::uint8_t bus_count = 0;
  std::array<std::uint8_t, kStatusBuses> bus_state{};
  std::array<std::uint8_t, kStatusBuses> bus_tx_errors{};
  std::array<std::uint8_t, kStatusBuses> bus_rx_errors{};
};

// The event stream over DDS (DESIGN §6 "Remote classifier", docs/ipc.md): the same records, each
// stamped with the writer's epoch — the RT run's identity (random, non-zero, fixed for the run),
// so a classifier on another host can tell a restarted RT process, as the shm segment's epoch does.
struct RemoteFeatureEvent {
  std::uint64_t epoch = 0;
  FeatureEventRecord event;
};
struct RemoteSignalSample {
  std::uint64_t epoch = 0;
  SignalSampleRecord sample;
};

static_assert(std::is_trivially_copyable_v<FeatureEventRecord>);
static_assert(std::is_trivially_copyable_v<RemoteFeatureEvent>);
static_assert(std::is_trivially_copyable_v<RemoteSignalSample>);
static_assert(std::is_trivially_copyable_v<SignalSampleRecord>);
static_assert(std::is_trivially_copyable_v<TaskLabel>);
static_assert(std::is_trivially_copyable_v<ThresholdUpdate>);
static_assert(std::is_trivially_copyable_v<OperatorInput>);
static_assert(std::is_trivially_copyable_v<RtStatus>);
// Fixed layouts: the shm header records these sizes, so a change is an ABI change.
static_assert(sizeof(FeatureEventRecord) == 56);
static_assert(sizeof(SignalSampleRecord) == 56);
static_assert(sizeof(TaskLabel) == 88);

}  // namespace teleassist::ipc
