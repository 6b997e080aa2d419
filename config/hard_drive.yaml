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

can:                              # DESIGN §5; load model and set-up in docs/can.md
  # Worst-case bit stuffing at 1 Mbit/s and 1 kHz: a drive costs 325 µs per cycle (RPDO1 6 B,
  # TPDO1 6 B, TPDO2 4 B), the SYNC 55 µs, a JR3 270 µs (FORCES + MOMENTS). Two drives on one
  # bus would be 70.5 %, so every joint has its own bus and the wrist bus also carries the JR3
  # (65.1 %); the other buses run at 38.1 %. On the robot use socketcan:canN URIs instead.
  buses:
    - name: master0                 # master joint 0
      uri: shm:teleassist-can0
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master1                 # master joint 1
      uri: shm:teleassist-can1
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master2                 # master joint 2
      uri: shm:teleassist-can2
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master3                 # master joint 3
      uri: shm:teleassist-can3
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master4                 # master joint 4
      uri: shm:teleassist-can4
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master5                 # master joint 5
      uri: shm:teleassist-can5
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: master6                 # master joint 6 + master JR3
      uri: shm:teleassist-can6
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave0                 # slave joint 0
      uri: shm:teleassist-can7
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave1                 # slave joint 1
      uri: shm:teleassist-can8
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave2                 # slave joint 2
      uri: shm:teleassist-can9
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave3                 # slave joint 3
      uri: shm:teleassist-can10
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave4                 # slave joint 4
      uri: shm:teleassist-can11
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave5                 # slave joint 5
      uri: shm:teleassist-can12
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
    - name: slave6                 # slave joint 6 + slave JR3
      uri: shm:teleassist-can13
      bitrate_bps: 1000000        # nominal bit rate; the bit-time budget uses it
      data_bitrate_bps: 0         # classic CAN
      rx_queue_frames: 256        # userspace bus RX queue per endpoint
      tx_queue_frames: 64         # userspace bus TX backlog before send() is busy
      socket_rcvbuf_bytes: 0      # SocketCAN SO_RCVBUF; 0 = kernel default
  drives:                         # CiA 402, CSP mode; node ID = joint + 1
    - device: master
      joint: 0
      bus: master0
      node_id: 1
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 1
      bus: master1
      node_id: 2
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 2
      bus: master2
      node_id: 3
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 3
      bus: master3
      node_id: 4
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 4
      bus: master4
      node_id: 5
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 5
      bus: master5
      node_id: 6
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: master
      joint: 6
      bus: master6
      node_id: 7
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 0
      bus: slave0
      node_id: 1
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 1
      bus: slave1
      node_id: 2
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 2
      bus: slave2
      node_id: 3
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 3
      bus: slave3
      node_id: 4
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 4
      bus: slave4
      node_id: 5
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 5
      bus: slave5
      node_id: 6
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
    - device: slave
      joint: 6
      bus: slave6
      node_id: 7
      counts_per_unit: 100000.0    # encoder counts per rad
      heartbeat_period_s: 0.1     # 0x1017 producer time
      heartbeat_timeout_s: 0.25   # no heartbeat this long = heartbeat loss (safe stop)
      sdo_timeout_s: 0.1
      stale_cycles: 5             # no TPDO for 5 cycles = stale
  jr3:
    - device: master
      bus: master6
      node_id: 16                # differs from the drive node IDs on the bus (DESIGN §5)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC, 1 kHz: FORCES + MOMENTS every ms
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
    - device: slave
      bus: slave6
      node_id: 16                # differs from the drive node IDs on the bus (DESIGN §5)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC, 1 kHz: FORCES + MOMENTS every ms
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
