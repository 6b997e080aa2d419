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
    models: models/hard_drive.yaml  # from `teleassist train` (config/models/make_models.sh, docs/training.md)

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

control:                          # admittance and assistance laws, DESIGN §3.2–3.3; docs/control.md
  admittance:                     # f_h + f_a − f_e = (M_n + M_a) ẍ + (D_n + D_a) ẋ per axis, AGR §3.1
    mass_kg: 12.0                 # M_n, every axis (or [x, y, z])
    damping_ns_per_m: 70.0        # D_n, every axis
    rotation:                     # orientation held by a quaternion mass-spring-damper, THMS eq. 14–15
      mass_kgm2: 0.02             # M_o
      damping_nms_per_rad: 4.0    # D_o
      stiffness_nm_per_rad: 40.0  # K_o
  assistance:
    blend_time_s: 0.02            # raised-cosine blend between laws, no force or velocity steps
    task_assistance:              # law per classified task (idle: none)
      transportation: transportation
      positioning: positioning
      carrying: carrying
    forced: auto                  # auto: law of the label; none or a task: fixed while grasped
    transportation:               # CT, AGR §2.2 / THMS §V-C1
      damping_ns_per_m: 30.0      # d_a on every axis
      human_force_scale: [1.0, 1.0, 0.1]   # f_az = −0.9 f_hz
    positioning:                  # CP, THMS §V-C2: CT plus f_axy = f_hxy
      damping_ns_per_m: 30.0
      human_force_scale: [2.0, 2.0, 0.1]
    carrying:                     # CA, AGR §2.2 / THMS §V-C3
      field:                      # vertical cylinder around the position registered at the first grasp
        diameter_m: 0.12
        stiffness_n_per_m: 200.0  # k_pf, pulls to the centre line inside the cylinder
        damping_ns_per_m: 25.0    # d_pf
        capture_band_m: 0.06      # pull fades to 0 over this band outside the rim (our choice)
      velocity_scale: 1.5         # commanded slave velocity × 1.5 (AGR)
      mass_reduction_mode: by     # AGR "reduced by" (M = 10 kg, D = 20 Ns/m); THMS: `to`
      mass_reduction_sites: both  # AGR applies M_a, D_a in both equations; THMS: slave
      mass_kg: 2.0                # m_a
      damping_ns_per_m: 50.0      # d_a
    static_friction:              # OIR §3 (not used in this scenario)
      gain: 1.0                   # k: f_a = k f_h while |ẋ| ≤ ε (OIR gives no value)
      velocity_threshold_m_per_s: 0.005   # ε (OIR gives no value)
devices:                          # DESIGN §4; frames, conventions and the DH source: docs/kinematics.md
  # Master and slave are Franka Emika Panda arms. DH parameters, joint limits and velocity
  # limits from Franka's "Robot and interface specifications" (modified/Craig DH).
  # Lengths in m, angles in rad; joint limits in rad (revolute) or m (prismatic), velocity
  # limits in rad/s or m/s. π/2 is written out as 1.5707963267948966.
  master: &panda
    kinematics:
      convention: modified        # T_i = Rx(alpha) Tx(a) Rz(theta) Tz(d); the joint adds to theta
      base: {position_m: [0, 0, 0], rpy_rad: [0, 0, 0]}     # DH frame 0 in the base frame
      tool: {position_m: [0, 0, 0.107], rpy_rad: [0, 0, 0]}  # flange: d = 0.107 m after joint 7
      joints:
        - {type: revolute, a_m: 0,       alpha_rad: 0,                   d_m: 0.333, theta_rad: 0, lower: -2.8973, upper: 2.8973,  max_velocity: 2.175}
        - {type: revolute, a_m: 0,       alpha_rad: -1.5707963267948966, d_m: 0,     theta_rad: 0, lower: -1.7628, upper: 1.7628,  max_velocity: 2.175}
        - {type: revolute, a_m: 0,       alpha_rad: 1.5707963267948966,  d_m: 0.316, theta_rad: 0, lower: -2.8973, upper: 2.8973,  max_velocity: 2.175}
        - {type: revolute, a_m: 0.0825,  alpha_rad: 1.5707963267948966,  d_m: 0,     theta_rad: 0, lower: -3.0718, upper: -0.0698, max_velocity: 2.175}
        - {type: revolute, a_m: -0.0825, alpha_rad: -1.5707963267948966, d_m: 0.384, theta_rad: 0, lower: -2.8973, upper: 2.8973,  max_velocity: 2.61}
        - {type: revolute, a_m: 0,       alpha_rad: 1.5707963267948966,  d_m: 0,     theta_rad: 0, lower: -0.0175, upper: 3.7525,  max_velocity: 2.61}
        - {type: revolute, a_m: 0.088,   alpha_rad: 1.5707963267948966,  d_m: 0,     theta_rad: 0, lower: -2.8973, upper: 2.8973,  max_velocity: 2.61}
    # JR3 measuring plane assumed 20 mm above the flange, axes along the flange axes.
    sensor: {position_m: [0, 0, 0.02], rpy_rad: [0, 0, 0]}
    tool_load:                    # what hangs on the sensor: Franka Hand 0.73 kg + ~0.17 kg of JR3
      mass_kg: 0.9
      com_m: [-0.01, 0, 0.04]     # in the sensor frame
    ik:                           # damped least squares, docs/kinematics.md
      damping: 0.01               # λ
      max_iterations: 100
      tolerance_m: 1.0e-5
      tolerance_rad: 1.0e-4
      max_step: 0.2               # rad per iteration (∞-norm)
      posture_gain: 0.001         # null-space pull per 1 ms cycle: time constant 1 s
      posture: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
    home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]   # "ready": elbow up, flange pointing down
    workspace_reference_m: [0.307, 0, 0.59]         # flange position at home
  slave: *panda
  gravity_m_per_s2: [0, 0, -9.81]  # in the base frame of each device
safety:                           # safety supervisor, DESIGN §4; behaviour in docs/safety.md
  max_human_force_n: 150.0        # |f_h| above this latches a safe stop (AGR DT is 17.8/19.8 N)
  max_environment_force_n: 200.0  # |f_e| at the slave's JR3
  max_velocity_m_per_s: 1.0       # |ẋ| measured and commanded, per device
  workspace:                      # end-effector position, world frame of each chain
    # In front of the Panda's base: x 0–0.8 m, y ±0.5 m, z 0.05–0.95 m; the home pose
    # (0.31, 0, 0.59) is inside (test/rt_core/shipped_workspace_test.cpp checks it).
    master: {shape: box, center_m: [0.4, 0.0, 0.5], half_extent_m: [0.4, 0.5, 0.45]}
    slave: {shape: box, center_m: [0.4, 0.0, 0.5], half_extent_m: [0.4, 0.5, 0.45]}
  stale_sensor_cycles: 10         # cycles in a row without a fresh JR3 force/moment pair
  stale_drive_cycles: 10          # cycles in a row without a TPDO from a drive
  stop_deceleration_m_per_s2: 5.0 # safe-stop ramp: 1 m/s comes to rest in 0.2 s
  max_consecutive_overruns: 10    # periods missed by RT-loop overruns in a row that stop the robot
  require_deadman: true           # DESIGN §4: a released deadman is a latched safe stop
  fault_reset_timeout_s: 0.5      # recovery waits this long for the drives' fault reset
  operator_input_lease_s: 0.1     # deadman/E-stop count this long after their last sample
  # A HIL bench: only teleassist-hil's operator input is accepted. On the robot:
  # teleassist-console, and the site's own ipc.dds.domain_id (docs/safety.md).
  console_writer: teleassist-hil

runtime:                          # RT thread set-up, DESIGN §4; docs/realtime.md
  policy: warn                    # enforce: refuse to start when a step fails (--rt-policy)
  priority: 80                    # SCHED_FIFO, 1–99
  cpu_affinity: []                # e.g. [3] for an isolated core (isolcpus); [] = not pinned
  lock_memory: true               # mlockall(MCL_CURRENT | MCL_FUTURE)
  tune_malloc: true               # mallopt: never trim, never mmap
  prefault_stack_kib: 256         # RT thread stack touched before the first cycle
  prefault_heap_mib: 32           # heap allocated, touched and freed at set-up
  cpu_dma_latency: true           # hold /dev/cpu_dma_latency at 0 µs (no deep C-states)
can:                              # DESIGN §5; load model and set-up in docs/can.md
  # Worst-case bit stuffing at 1 Mbit/s and 1 kHz: a drive costs 325 µs per cycle (RPDO1 6 B,
  # TPDO1 6 B, TPDO2 4 B), the SYNC 55 µs, a JR3 pair 270 µs (FORCES + MOMENTS). Two drives on
  # one bus would be 70.5 %, so every joint has its own bus and the wrist bus also carries the
  # JR3 in sync mode, one pair per SYNC (65.1 %; async would add a pair: 92 %, docs/jr3.md); the
  # other buses run at 38.1 %. On the robot use socketcan:canN URIs and tx_queue_frames: 4.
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
      acquisition: sync           # START_SYNC: a pair per SYNC (the firmware answers SYNC anyway)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC period; unused in sync mode
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
    - device: slave
      bus: slave6
      node_id: 16                # differs from the drive node IDs on the bus (DESIGN §5)
      acquisition: sync           # START_SYNC: a pair per SYNC (the firmware answers SYNC anyway)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC period; unused in sync mode
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
ipc:                              # DESIGN §6, docs/ipc.md
  event_stream:                   # RT process -> classifier
    transport: shm                # shm: POSIX shared memory (same host) | dds: DDS topics (remote classifier)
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
    # A label is valid while the classifier lives: between symbols it republishes the ranking in
    # force against the newest signal sample (THMS §IV-B2, AGR §2.4; docs/ipc.md "Label
    # validity"). A dead classifier's label lapses after timeout_s: assistance falls back to none.
    timeout_s: 0.5
    republish_period_s: 0.1       # < timeout_s
  classifier:                     # the teleassist-classifier process
    priority: 40                  # SCHED_FIFO, below the RT loop
    cpu_affinity: []              # CPUs to pin to; [] = no pinning

simulation:                       # HIL plant and operator model, DESIGN §8; docs/hil.md
  scenario: hard_drive            # must match scenario.name
  start_delay_s: 1.0              # operator holds still (gripper closes at 30 %) before the first phase
  end_rest_s: 1.0                 # after the last phase before the run is finished
  hard_drive:
    # Positions relative to the slave's home tool position (FK of devices.slave.home, the
    # flange at about (0.307, 0, 0.59)); the plant checks every waypoint against the devices'
    # reach at the home orientation and the safety workspace boxes.
    object_mass_kg: 1.5           # 3.5" drive in its sled (~0.7 kg drive + carrier)
    lift_height_m: 0.06           # carry path height above the slot mouth / exchange surface
    grasp_tolerance_m: 0.015      # the gripper grasps a drive whose grasp point is this close
    settle_s: 0.6                 # hold at a goal; belongs to the next phase (the operator has switched)
    slot:
      inserted_offset_m: [0, 0, 0]  # the broken drive sits in the slot at the home pose
      pull_direction: [-1, 0, 0]    # out of the rack towards the robot's base
      length_m: 0.12              # drive travel on the rails
      clearance_m: 0.001          # lateral/vertical play each side
      entry_tolerance_m: 0.005    # lead-in chamfer at the mouth
      face_half_extent_m: 0.1     # rack face around the mouth (sideways, above; below: to the base)
      # Stable against the 12 kg / 70 Ns/m admittance with the loop's 1–2 ms delay: 10 kN/m with
      # 100 Ns/m (ζ ≈ 0.1) rattled between rail and cover and grew into an environment-force
      # stop in 4 of 6 unassisted lock-step trials; 5 kN/m with 500 Ns/m (ζ ≈ 1.3) ran all.
      wall_stiffness_n_per_m: 5000.0
      wall_damping_ns_per_m: 500.0
      friction:                   # drive sled on steel rails
        static_coefficient: 0.3
        kinetic_coefficient: 0.2
        viscous_ns_per_m: 5.0
        stick_stiffness_n_per_m: 5000.0
        stick_damping_ns_per_m: 250.0
        stick_velocity_m_per_s: 0.002
      connector_length_m: 0.01    # last 10 mm: the connector engages
      connector_friction_factor: 3.0  # stick-slip near the end stop
    exchange:                     # table the drive is put down on
      offset_m: [-0.05, 0.25, -0.05]
      half_extent_m: [0.15, 0.15]
      grasp_height_m: 0.02        # grasp point above the drive's bottom face
      stiffness_n_per_m: 5000.0   # as the slot walls
      damping_ns_per_m: 500.0
      friction:
        static_coefficient: 0.4
        kinetic_coefficient: 0.3
        viscous_ns_per_m: 2.0
        stick_stiffness_n_per_m: 5000.0
        stick_damping_ns_per_m: 250.0
        stick_velocity_m_per_s: 0.002
    timing:                       # [min, max] s of each phase's motion (÷ speed_scale), uniform per trial
      pull_out_s: [2.5, 4.0]      # CT
      carry_s: [4.0, 5.5]         # CA (both carries)
      swap_s: [2.0, 3.0]          # idle: release, grasp the new one
      insert_s: [2.5, 4.0]        # CT
      align_s: [3.0, 5.0]         # CP: 3-5 small corrections (OIR §4, AGR §2.2 T3)
      release_s: [1.0, 1.5]       # idle
  operator:                       # f_h = K(e)(x_ref − x_m(t−τ)) + D(ẋ_ref − ẋ_m(t−τ)) + f_ff + noise
    profile: nominal              # teleassist-hil --operator PROFILE overrides
    profiles:
      nominal:                    # relaxed arm tracking a reference
        stiffness_n_per_m: 300.0
        damping_ns_per_m: 80.0    # phase margin ≥ 30° with τ against CA's 10 kg / 20 Ns/m
        speed_scale: 1.0
        force_noise_n: 0.3
        reaction_delay_s: 0.08    # long-latency reflex
        tremor_n: 0.3             # physiological tremor, 8–12 Hz band
        tremor_hz: 10.0
        drift_n: 0.5
        drift_time_constant_s: 2.0
        stiffening_per_m: 20.0    # K doubles at 5 cm error
        max_stiffness_factor: 2.0
        persistence_time_s: 1.0   # pushes harder while an error persists (friction, a wrong assistance)
        persistence_ratio: 4.0    # ... by at most 4× the spring force, fading as the error closes
        visual_time_constant_s: 0.3
        max_force_n: 60.0
        weight_feedforward: 1.0
      firm:                       # co-contracted, quicker
        stiffness_n_per_m: 500.0
        damping_ns_per_m: 100.0
        speed_scale: 1.3
        force_noise_n: 0.4
        reaction_delay_s: 0.05
        tremor_n: 0.4
        stiffening_per_m: 30.0
      gentle:                     # compliant, slower, visual delay
        stiffness_n_per_m: 180.0
        damping_ns_per_m: 60.0
        speed_scale: 0.75
        force_noise_n: 0.2
        reaction_delay_s: 0.1
        tremor_n: 0.5
        stiffening_per_m: 15.0
    # --population N draws each trial's operator uniformly from these ranges (one per profile key);
    # sources in docs/simulation.md "Operator population".
    population:
      stiffness_n_per_m: [150.0, 800.0]     # hand endpoint stiffness, relaxed moving .. co-contracted
      damping_ns_per_m: [30.0, 140.0]       # intrinsic hand viscosity + tracking velocity term
      speed_scale: [0.7, 1.4]
      force_noise_n: [0.1, 0.6]             # signal-dependent force noise
      reaction_delay_s: [0.05, 0.12]        # long-latency stretch response
      tremor_n: [0.1, 0.8]                  # physiological tremor
      tremor_hz: [8.0, 12.0]
      drift_n: [0.2, 1.0]
      drift_time_constant_s: [1.0, 4.0]
      stiffening_per_m: [10.0, 40.0]
      max_stiffness_factor: [1.5, 3.0]
      persistence_time_s: [0.5, 2.0]
      persistence_ratio: [2.0, 6.0]
      visual_time_constant_s: [0.15, 0.5]   # visually guided corrections
      max_force_n: [40.0, 80.0]
      weight_feedforward: [0.8, 1.2]
      intrinsic_share: [0.45, 0.99]         # muscle impedance acting without the reflex delay
