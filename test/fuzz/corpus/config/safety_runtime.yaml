scenario: {name: hard_drive}
safety:
  max_human_force_n: 90
  workspace:
    master: {shape: sphere, center_m: [0.1, -0.2, 0.3], radius_m: 0.25}
    slave: {shape: box, half_extent_m: [0.4, 0.3, 0.2]}
  stale_sensor_cycles: 3
  max_consecutive_overruns: 1
  require_deadman: false
runtime: {policy: enforce, priority: 99, cpu_affinity: [1, 3], prefault_heap_mib: 1}
