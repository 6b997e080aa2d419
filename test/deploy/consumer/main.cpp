// classify_symbols MODELS: reads a teleassist model file, draws 21 sequences of 200 symbols
// from each task's HMM (seeded) and classifies each with the incremental classifier of the first
// classifier in the file, printing "<generating task>: T(1) right in k of 21" per task. Exit 0
// when every task is recognised in most of its draws, 1 when one is not, 2 on a bad model file.
// Most, not every: the task models overlap (a 200-symbol draw of the shipped hard drive's
// transportation HMM scores higher under positioning in about a fifth of the seeds), so one
// draw per task made this test a bet on its seed.
#include <iostream>
#include <random>
#include <stdexcept>

#include "teleassist/classifier_service/classifier.hpp"
#include "teleassist/classifier_service/hmm_sampling.hpp"
#include "teleassist/classifier_service/model_file.hpp"

namespace cls = teleassist::classifier;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: classify_symbols MODELS\n";
    return 2;
  }
  cls::ModelSet models;
  try {
    models = cls::read_model_file(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
  const cls::TaskClassifierModel& classifier = models.classifiers.at(0);
  constexpr int kDraws = 21;
  std::mt19937_64 rng(1);
  bool every_task = true;
  for (const cls::TaskModel& generating : classifier.models) {
    int right = 0;
    for (int draw = 0; draw < kDraws; ++draw) {
      cls::IncrementalTaskClassifier c(classifier);
      for (cls::Symbol s : cls::sample_sequence(generating.hmm, 200, rng)) c.push(s);
      if (c.ranking(cls::ScoreMode::per_symbol).best() == generating.task) ++right;
    }
    std::cout << cls::to_string(generating.task) << ": T(1) right in " << right << " of " << kDraws
              << '\n';
    if (2 * right <= kDraws) every_task = false;
  }
  return every_task ? 0 : 1;
}
