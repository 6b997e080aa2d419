scenario: {name: hard_drive}
control:
  admittance: {mass_kg: [12, 11, 10], damping_ns_per_m: 70,
               rotation: {mass_kgm2: 0.02, damping_nms_per_rad: 4, stiffness_nm_per_rad: 40}}
  assistance:
    blend_time_s: 0.02
    task_assistance: {transportation: transportation, positioning: static_friction, carrying: carrying}
    transportation: {damping_ns_per_m: 30, human_force_scale: [1, 1, 0.1]}
    positioning: {damping_ns_per_m: [30, 30, 30], human_force_scale: [2, 2, 0.1]}
    carrying:
      field: {diameter_m: 0.12, stiffness_n_per_m: 200, damping_ns_per_m: 25, capture_band_m: 0.06}
      velocity_scale: 1.5
      mass_reduction_mode: to
      mass_reduction_sites: slave
      mass_kg: 2
      damping_ns_per_m: 50
    static_friction: {gain: 1, velocity_threshold_m_per_s: 0.005}
