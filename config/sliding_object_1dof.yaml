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
    models: models/sliding_object_1dof.yaml  # from `teleassist train` (config/models/make_models.sh)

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

control:                          # DESIGN §3.2–3.3; docs/control.md
  admittance:
    # OIR §3: the operator moves "a rigid object with a mass of 3 kg" on rigid ground with
    # viscous friction μv = 0; the admittance renders that object's inertia (M = 3 kg, D = 0, the
    # pure-mass limit of the exact discretisation) and the plant adds the static and kinetic
    # friction f_st + f_k as f_e. OIR gives no other admittance values. Only x moves.
    mass_kg: 3.0
    damping_ns_per_m: 0.0
    rotation:                     # unused by the 1-DOF device, THMS values
      mass_kgm2: 0.02
      damping_nms_per_rad: 4.0
      stiffness_nm_per_rad: 40.0
  assistance:
    blend_time_s: 0.02
    task_assistance:              # OIR §3: positioning = static friction compensation,
      transportation: none        # transportation unassisted ("the assistance is switched off")
      positioning: static_friction
      carrying: none              # no carrying task here: CA is never selected, so its values
                                  # (defaults) are not checked against M = 3 kg, D = 0
    forced: auto                  # auto: law of the label; none or a task: fixed while grasped
    static_friction:              # OIR §3: f_a = k f_h while |ẋ| ≤ ε, else 0
      # OIR gives neither k nor ε. k = 1 halves the human force needed to break the 3 kg object
      # loose (μs·m·g = 14.7 N → 7.4 N); ε is a few times the velocity noise of a stopped device.
      gain: 1.0
      velocity_threshold_m_per_s: 0.005
devices:                          # DESIGN §4, docs/kinematics.md
  # Master and slave are one prismatic joint along the base x axis [OIR §3].
  master: &axis
    kinematics:
      convention: modified
      # A prismatic joint moves along z of its DH frame: pitch frame 0 by +90° so that z is base
      # x, and the tool frame back by −90° so that tool and sensor axes are the base axes.
      base: {position_m: [0, 0, 0], rpy_rad: [0, 1.5707963267948966, 0]}
      tool: {position_m: [0, 0, 0], rpy_rad: [0, -1.5707963267948966, 0]}
      joints:
        - {type: prismatic, a_m: 0, alpha_rad: 0, d_m: 0, theta_rad: 0, lower: -0.5, upper: 0.5, max_velocity: 1.0}
    sensor: {position_m: [0, 0, 0], rpy_rad: [0, 0, 0]}
    tool_load:                    # the handle on the sensor; the axis is horizontal
      mass_kg: 0.25
      com_m: [0, 0, 0.03]
    ik:
      damping: 0.01
      max_iterations: 100
      tolerance_m: 1.0e-5
      tolerance_rad: 1.0e-4
      max_step: 0.2               # m per iteration
      posture_gain: 0             # one joint: no null space
      posture: [0]
    home: [0]
    workspace_reference_m: [0, 0, 0]
  slave: *axis
  gravity_m_per_s2: [0, 0, -9.81]
safety:                           # safety supervisor, DESIGN §4; docs/safety.md
  max_human_force_n: 100.0        # |f_h|; the 3 kg object needs about 15 N to break away
  max_environment_force_n: 200.0  # the rendered object has no slave JR3; kept for the schema
  max_velocity_m_per_s: 0.5       # the linear axis
  workspace:                      # one prismatic joint along x
    master: {shape: box, center_m: [0.0, 0.0, 0.0], half_extent_m: [0.3, 0.01, 0.01]}
    slave: {shape: box, center_m: [0.0, 0.0, 0.0], half_extent_m: [0.3, 0.01, 0.01]}
  stale_sensor_cycles: 10
  stale_drive_cycles: 10
  stop_deceleration_m_per_s2: 2.5 # 0.5 m/s comes to rest in 0.2 s
  max_consecutive_overruns: 10
  require_deadman: true
  fault_reset_timeout_s: 0.5
  operator_input_lease_s: 0.1     # deadman/E-stop count this long after their last sample
  # A HIL bench: only teleassist-hil's operator input is accepted. On the robot:
  # teleassist-console, and the site's own ipc.dds.domain_id (docs/safety.md).
  console_writer: teleassist-hil

runtime:                          # docs/realtime.md
  policy: warn
  priority: 80
  cpu_affinity: []
  lock_memory: true
  tune_malloc: true
  prefault_stack_kib: 256
  prefault_heap_mib: 32
  cpu_dma_latency: true
can:                              # DESIGN §5; load model and set-up in docs/can.md
  # Worst-case bit stuffing at 1 Mbit/s and 1 kHz: drive 325 µs + SYNC 55 µs + JR3 pair per
  # SYNC 270 µs = 65.1 % per bus (the JR3 in sync mode; docs/jr3.md). All four devices on one
  # bus would need 124 %, so each device has its own bus with its JR3. On the robot use
  # socketcan:canN URIs and tx_queue_frames: 4 instead.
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
      acquisition: sync           # START_SYNC: a pair per SYNC (the firmware answers SYNC anyway)
      cutoff_hz: 100.0            # firmware low-pass
      sample_period_s: 0.001      # START_ASYNC period; unused in sync mode
      ack_timeout_s: 0.1
      settle_s: 0.5               # wait after start before ZERO_OFFS
      stale_cycles: 5
    - device: slave
      bus: slave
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
    timeout_s: 0.5                # a dead classifier's label lapses after this: assistance none
    republish_period_s: 0.1       # the ranking in force, republished while no symbol arrives
  classifier:                     # the teleassist-classifier process
    priority: 40                  # SCHED_FIFO, below the RT loop
    cpu_affinity: []              # CPUs to pin to; [] = no pinning

simulation:                       # HIL plant and operator model, DESIGN §8; docs/hil.md
  scenario: sliding_object_1dof   # must match scenario.name
  start_delay_s: 1.0              # operator holds still before the first phase
  end_rest_s: 1.0                 # after the last phase before the run is finished
  sliding_object_1dof:            # OIR §3: the admittance renders the 3 kg mass, the plant the friction
    object_mass_kg: 3.0           # N = m·g = 29.4 N: break-away μs·N = 14.7 N, sliding μk·N = 5.9 N
    friction:
      static_coefficient: 0.5     # OIR §3
      kinetic_coefficient: 0.2    # OIR §3
      viscous_ns_per_m: 0.0       # OIR §3: μv = 0
      stick_stiffness_n_per_m: 5000.0  # presliding spring (our choice): 3 mm at break-away
      stick_damping_ns_per_m: 250.0    # ~critical with the 3 kg admittance mass
      stick_velocity_m_per_s: 0.002
    phases: 8                     # transportation/positioning, half each, randomly ordered per seed
    transportation_distance_m: [0.12, 0.22]   # long moves
    positioning_distance_m: [0.01, 0.04]      # short precise moves (≥ 1 cm: the operator breaks the object away)
    transportation_s: [1.5, 2.5]
    positioning_s: [2.5, 4.0]     # 3-5 small corrections: "several iterations" (OIR §4)
    travel_limit_m: 0.25          # goals within ±0.25 m of home (joint ±0.5 m, workspace ±0.3 m)
    settle_s: 0.8
  operator:                       # f_h = K(e)(x_ref − x_m(t−τ)) + D(ẋ_ref − ẋ_m(t−τ)) + f_p + noise
    profile: nominal
    # Against the undamped 3 kg admittance the delayed impedance needs a lower K and τ than the
    # hard-drive file (phase margin ≥ 20° at the stiffened K; docs/hil.md).
    profiles:
      nominal:
        stiffness_n_per_m: 150.0
        damping_ns_per_m: 60.0
        speed_scale: 1.0
        force_noise_n: 0.3
        reaction_delay_s: 0.04
        tremor_n: 0.3
        tremor_hz: 10.0
        drift_n: 0.3
        drift_time_constant_s: 2.0
        stiffening_per_m: 20.0
        max_stiffness_factor: 2.0
        persistence_time_s: 0.5   # builds the 14.7 N break-away force on short moves
        persistence_ratio: 8.0    # 1 cm error: up to ~15 N in total
        visual_time_constant_s: 0.3
        max_force_n: 60.0
        weight_feedforward: 0.0   # horizontal axis: no weight to carry
      firm:
        stiffness_n_per_m: 250.0
        damping_ns_per_m: 70.0
        speed_scale: 1.3
        force_noise_n: 0.4
        reaction_delay_s: 0.03
        tremor_n: 0.4
        max_stiffness_factor: 2.0
        persistence_time_s: 0.4
        persistence_ratio: 8.0
        weight_feedforward: 0.0
      gentle:
        stiffness_n_per_m: 100.0
        damping_ns_per_m: 55.0
        speed_scale: 0.75
        force_noise_n: 0.2
        reaction_delay_s: 0.06
        tremor_n: 0.5
        max_stiffness_factor: 2.0
        persistence_time_s: 0.7
        persistence_ratio: 8.0
        weight_feedforward: 0.0
    # --population N: the built-in ranges (docs/simulation.md "Operator population") except the
    # ones this scenario's profiles set apart: no weight on the horizontal axis, the profiles'
    # shorter, stronger push build-up against static friction.
    population:
      persistence_time_s: [0.3, 1.0]
      persistence_ratio: [4.0, 10.0]
      weight_feedforward: [0.0, 0.0]
