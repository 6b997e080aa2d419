# teleassist — 1-DOF sliding object scenario [DESIGN §3.1; OIR §3].
#
# One linear axis (x); a haptically rendered 3 kg object slides on rigid ground with friction
# f_f = f_st + f_k + f_v (μs = 0.5, μk = 0.2, μv = 0). Tasks: transportation and positioning,
# randomly concatenated; the positioning assistance is static friction compensation.
# Every key is documented in docs/configuration.md.

scenario:
  name: sliding_object_1dof
  sample_rate_hz: 1000

recognition:
  features:                       # THMS §IV-A (OIR uses the same feature extraction)
    # With one axis the norms are absolute values: |f_h| (N), |f_e| (N), |x_m| (m), |ẋ_m| (m/s).
    signals: [human_force_norm, environment_force_norm, master_position_norm, master_velocity_norm]
    subranges: 4                  # G; 8-bit CFN, M = 256 symbols
    hysteresis:
      statistic: variance         # THMS eq. 1–2: 1.5 × variance at steady state
      factor: 1.5

  kmeans:
    max_iterations: 100
    tolerance: 1.0e-6

  adaptation:                     # THMS eq. 7–8
    enabled: true
    decay_c: -5.0                 # 1/(signal unit), c < 0
    min_samples_per_task: 5000
    update_period_s: 10.0

  hmm:
    state_candidates: [3, 4, 5, 6]
    restarts: 5
    max_iterations: 100
    tolerance: 1.0e-6
    emission_floor: 1.0e-5
    validation_fraction: 0.1
    seed: 1

  classifier:
    # OIR §2.2: one classifier per assistance (none, static friction compensation), switched by
    # the currently active assistance.
    mode: per_assistance
    score: per_symbol
    idle_from_grasp: true         # no grasp in this scenario: idle never occurs

agreement:
  # OIR switches classifiers instead of correcting them; the AGR agreement criterion is off.
  # The thresholds below are the AGR values mapped to the single axis, for experiments.
  enabled: false
  adaptation_timer_s: 0.1
  transportation:
    axes: [x]
    interactive_force_n: 17.8
  positioning:
    axes: [x]
    interactive_force_n: 19.8
  carrying:                       # no carrying task in this scenario
    axes: [x]
    interactive_acceleration_m_per_s2: [1.2, 1.2, 1.2]
    lowpass_hz: 8.0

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
