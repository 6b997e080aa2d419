scenario: {name: sliding_object_1dof}
devices:
  master:
    kinematics:
      convention: standard
      base: {position_m: [0, 0, 0.1], rpy_rad: [0, 1.5707963267948966, 0]}
      tool: {position_m: [0, 0, 0.05], rpy_rad: [0, 0, 0]}
      joints:
        - {type: prismatic, a_m: 0, alpha_rad: 0, d_m: 0, theta_rad: 0, lower: -0.5, upper: 0.5, max_velocity: 1}
        - {type: revolute, a_m: 0.3, alpha_rad: 1.5, d_m: 0.1, theta_rad: 0.2, lower: -2, upper: 2, max_velocity: 2}
    sensor: {position_m: [0, 0, 0.02], rpy_rad: [0, 0, 0.3]}
    tool_load: {mass_kg: 0.5, com_m: [0, 0, 0.04]}
    ik: {damping: 0.02, max_iterations: 50, tolerance_m: 1.0e-4, tolerance_rad: 1.0e-3, max_step: 0.1, posture_gain: 0.01, posture: [0, 0.5]}
    home: [0.1, -0.2]
    workspace_reference_m: [0.2, 0, 0.1]
  slave:
    home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  gravity_m_per_s2: [0, 0, -9.81]
