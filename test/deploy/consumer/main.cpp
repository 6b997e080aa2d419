// classify_symbols MODELS: reads a teleassist model file, draws 200 symbols from each task's
// HMM (seeded) and classifies them with the incremental classifier of the first classifier in
// the file, printing "<generating task> -> <T(1)>" per task. Exit 0 when every task is
// recognised, 1 when one is not, 2 on a bad model file.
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
  std::mt19937_64 rng(1);
  int wrong = 0;
  for (const cls::TaskModel& generating : classifier.models) {
    cls::IncrementalTaskClassifier c(classifier);
    for (cls::Symbol s : cls::sample_sequence(generating.hmm, 200, rng)) c.push(s);
    const cls::Task best = c.ranking(cls::ScoreMode::per_symbol).best();
    std::cout << cls::to_string(generating.task) << " -> " << cls::to_string(best) << '\n';
    if (best != generating.task) ++wrong;
  }
  return wrong == 0 ? 0 : 1;
}
