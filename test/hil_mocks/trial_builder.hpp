#pragma once
// Synthetic recordings with known answers for the evaluation and report tests: 1 kHz rows
// (t = i · 1 ms) built phase by phase, labels overwritten in chosen time intervals.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::test {

class TrialBuilder {
 public:
  static constexpr std::uint8_t id(ipc::TaskId t) { return static_cast<std::uint8_t>(t); }

  // `seconds` of ground truth `gt` with both labels = gt (a perfect classifier) and grasp on
  // for every task but idle.
  TrialBuilder& phase(ipc::TaskId gt, double seconds, ipc::RecordedVec3 f_h = {},
                      ipc::RecordedVec3 f_e = {}) {
    const auto n = static_cast<std::size_t>(seconds * 1000.0 + 0.5);
    for (std::size_t k = 0; k < n; ++k) {
      ipc::RecordingRow r;
      r.cycle = rows_.size();
      r.time_s = static_cast<double>(rows_.size()) * 1e-3;
      r.ground_truth = id(gt);
      r.raw_label = id(gt);
      r.corrected_label = id(gt);
      r.label_status = ipc::RecordedLabelStatus::fresh;
      r.grasp = gt != ipc::TaskId::idle;
      r.human_force_n = f_h;
      r.environment_force_n = f_e;
      rows_.push_back(r);
    }
    return *this;
  }
  // Sets the raw (and/or corrected) label of the samples with from_s ≤ t < to_s
  // (sample indices, so the interval is exact at 1 kHz).
  TrialBuilder& raw(double from_s, double to_s, std::uint8_t label) {
    for_range(from_s, to_s, [label](ipc::RecordingRow& r) { r.raw_label = label; });
    return *this;
  }
  TrialBuilder& corrected(double from_s, double to_s, std::uint8_t label) {
    for_range(from_s, to_s, [label](ipc::RecordingRow& r) { r.corrected_label = label; });
    return *this;
  }
  TrialBuilder& both(double from_s, double to_s, std::uint8_t label) {
    return raw(from_s, to_s, label).corrected(from_s, to_s, label);
  }
  template <class F>
  TrialBuilder& for_range(double from_s, double to_s, F f) {
    const auto a = static_cast<std::size_t>(from_s * 1000.0 + 0.5);
    const auto b = static_cast<std::size_t>(to_s * 1000.0 + 0.5);
    for (std::size_t i = a; i < b && i < rows_.size(); ++i) f(rows_[i]);
    return *this;
  }

  [[nodiscard]] hil_mocks::Trial trial(std::string name = "trial") const {
    return {std::move(name), rows_};
  }
  [[nodiscard]] const std::vector<ipc::RecordingRow>& rows() const { return rows_; }

  void write(const std::filesystem::path& file) const {
    std::ofstream out(file);
    ipc::RecordingWriter w(out);
    for (const auto& r : rows_) w.write(r);
  }

 private:
  std::vector<ipc::RecordingRow> rows_;
};

}  // namespace teleassist::test
