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

can:                              # DESIGN §5; load model and set-up in docs/can.md
  # Worst-case bit stuffing at 1 Mbit/s and 1 kHz: drive 325 µs + SYNC 55 µs + JR3 270 µs =
  # 65.1 % per bus. All four devices on one bus would need 124 %, so each device has its own
  # bus with its JR3. On the robot use socketcan:canN URIs instead.
  buses:
    - name: master                 # master device + its JR3
      uri: shm:teleassist-can0
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave                 # slave device + its JR3
      uri: shm:teleassist-can1
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
  drives:                         # CiA 402, CSP mode, one prismatic joint per device
    - device: master
      joint: 0
      bus: master
      node_id: 1
      counts_per_unit: 1000000.0    # encoder counts per m
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 0
      bus: slave
      node_id: 1
      counts_per_unit: 1000000.0    # encoder counts per m
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
  jr3:
    - device: master
      bus: master
      node_id: 16                # differs from the drive node IDs on the bus (DESIGN §5)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC, 1 kHz: FORCES + MOMENTS every ms
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
    - device: slave
      bus: slave
      node_id: 16                # differs from the drive node IDs on the bus (DESIGN §5)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC, 1 kHz: FORCES + MOMENTS every ms
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
