# Simulated CAN nodes (JR3, CiA 402 drives), plant, operator and the HIL runners (DESIGN §8).
teleassist_module(hil_mocks DEPS teleassist::drivers teleassist::rt_core teleassist::config
  PRIVATE_DEPS fmt::fmt)
