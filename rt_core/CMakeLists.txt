# Kinematics, gravity compensation, admittance control, assistance laws, agreement criterion and
# correction, safety supervisor, the control cycle and the RT runtime (DESIGN §4).
# Links only the RT-safe recognition part of classifier_service (feature extraction).
teleassist_module(rt_core DEPS teleassist::config teleassist::drivers
  teleassist::feature_extraction Eigen3::Eigen PRIVATE_DEPS fmt::fmt)
