# teleassist — hard-drive exchange scenario [DESIGN §3.1; THMS §V, AGR §3].
#
# Pull the broken drive out of the rack (CT) → carry it (CA) → release / grasp the new one
# (idle) → carry it back (CA) → insert (CT) → align the holes (CP) → release (idle).
#
# Units are SI and written in the key names (_hz, _s, _n, _m_per_s2) or in the comments.
# Every key is documented in docs/configuration.md; `teleassist check-config FILE` prints the
# resolved configuration with all defaults filled in.

scenario:
  name: hard_drive
  sample_rate_hz: 1000            # THMS §V-A: all controllers ran and recorded at 1 kHz

recognition:
  features:                       # THMS §IV-A, DESIGN §3.4
    # D = 4 signals, Euclidean norms over x, y, z: |f_h| (N), |f_e| (N), |x_m| relative to the
    # workspace reference (m), |ẋ_m| (m/s).
    signals: [human_force_norm, environment_force_norm, master_position_norm, master_velocity_norm]
    subranges: 4                  # G; CFN = D·⌈log2 G⌉ = 8 bits, M = 256 symbols (eq. 3)
    hysteresis:                   # THMS eq. 1–2
      statistic: variance         # THMS: "1.5 times the variance of the deviation ... at steady state"
      factor: 1.5
      # values: [0.1, 0.1, 0.001, 0.001]   # explicit δ_d per signal (signal units) instead
    # thresholds: G−1 = 3 strictly increasing values per signal (signal units). Left out here:
    # they come from K-means on training data (THMS eq. 4–6) and are stored in the model file.
    # thresholds: [[2.0, 6.0, 12.0], [1.0, 5.0, 15.0], [0.05, 0.15, 0.3], [0.02, 0.08, 0.2]]

  kmeans:                         # THMS eq. 4–6, Lloyd's algorithm with G clusters
    max_iterations: 100
    tolerance: 1.0e-6             # largest centre movement to stop (signal units)

  adaptation:                     # online threshold adaptation, THMS eq. 7–8
    enabled: true
    # w(δ) = e^{cδ}, c < 0; δ = |tth − th| in the signal's unit (N, m or m/s), so c is in
    # 1/(signal unit). THMS gives no value; −5 keeps only small threshold moves.
    decay_c: -5.0
    min_samples_per_task: 5000    # samples (5 s at 1 kHz) of a task before tth is computed
    update_period_s: 10.0         # how often new thresholds are published

  hmm:                            # discrete HMMs, THMS §IV-B
    state_candidates: [3, 4, 5, 6]  # THMS §IV-B3: k candidates per task, best of k^R combinations
    restarts: 5                   # random Baum-Welch restarts per candidate
    max_iterations: 100
    tolerance: 1.0e-6             # relative log-likelihood improvement
    emission_floor: 1.0e-5        # b_j(k) ≥ floor, so unseen symbols are not impossible; M·floor < 1
    validation_fraction: 0.1      # THMS §IV-B1: 90 % train, 10 % validate
    seed: 1

  classifier:
    mode: pooled                  # THMS: one HMM per task over data from every assistance
    score: per_symbol             # log P(O_L|λ)/L; `raw` reproduces THMS eq. 12 literally
    idle_from_grasp: true         # T1 idle from the grasp state, not from an HMM (DESIGN §3.1)
    # models: models/hard_drive.yaml   # written by `teleassist train`; relative to this file

agreement:                        # agreement criterion and correction, AGR §2.4–2.5
  enabled: true
  adaptation_timer_s: 0.1         # AGR Fig. 4: time a correction may last while DC stays 1
  transportation:                 # CT: interactive force in z (AGR eq. 1–2)
    axes: [z]
    interactive_force_n: 17.8     # AGR §3.1
  positioning:                    # CP: interactive force in z
    axes: [z]
    interactive_force_n: 19.8     # AGR §3.1
  carrying:                       # CA: interactive acceleration, low-passed
    axes: [x, y, z]
    interactive_acceleration_m_per_s2: [1.2, 1.2, 1.2]   # AGR §3.1, per axis
    lowpass_hz: 8.0               # AGR §3.1

ipc:                              # DESIGN §6, docs/ipc.md
  event_stream:                   # POSIX shared memory, RT process -> classifier (same host)
    name: /teleassist-events      # shm name ('/' + name, no further '/')
    event_capacity: 4096          # feature events, power of two; the RT side drops (and counts) when full
    sample_capacity: 16384        # 1 kHz signal samples, power of two: 16 s of backlog
    access: owner                 # owner: mode 0600 | group: mode 0660 for the group below
    # group: teleassist           # required with access: group
  dds:
    domain_id: 0                  # [0, 232]
    profile: dds/cyclonedds-loopback.xml   # relative to this file; loopback only, no multicast
    status_rate_hz: 10.0          # RtStatus on rt/teleassist/status
  labels:
    timeout_s: 0.5                # older labels are ignored: assistance falls back to none
  classifier:                     # the teleassist-classifier process
    priority: 40                  # SCHED_FIFO, below the RT loop
    cpu_affinity: []              # CPUs to pin to; [] = no pinning
