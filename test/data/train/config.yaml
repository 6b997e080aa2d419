# Configuration of the committed training reference (docs/training.md, "Reference data").
# The recordings in recordings/ come from test/classifier/training_synthetic.hpp (two feature
# signals, three levels); training them with this file must give expected_models.yaml byte for
# byte (test TrainCli.CommittedReferenceRegeneratesByteIdentically).
scenario:
  name: hard_drive
  sample_rate_hz: 16          # a toy rate: keeps the committed recordings a few kB
recognition:
  features:
    signals: [human_force_norm, environment_force_norm]
    subranges: 3              # M = 16 symbols
    hysteresis:
      statistic: variance     # THMS: 1.5 × variance at steady state
      factor: 1.5
  hmm:
    state_candidates: [2, 3]
    restarts: 2
    max_iterations: 20
    seed: 1
  classifier:
    mode: pooled
