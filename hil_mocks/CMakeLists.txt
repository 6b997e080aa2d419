# Simulated CAN nodes (JR3, CiA 402 drives), plant, operator and the HIL runners (DESIGN §8).
teleassist_module(hil_mocks DEPS teleassist::drivers teleassist::rt_core teleassist::config
  teleassist::ipc teleassist::classifier_service
  PRIVATE_DEPS fmt::fmt)

# teleassist-hil: the simulated nodes of a configuration on its shm: buses at 1 kHz (docs/hil.md).
add_executable(teleassist-hil app/teleassist_hil_main.cpp)
target_link_libraries(teleassist-hil PRIVATE teleassist::hil_mocks teleassist::config
  teleassist::ipc teleassist::ipc_dds
  teleassist_warnings CLI11::CLI11 fmt::fmt Threads::Threads)
