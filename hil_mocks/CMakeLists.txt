# Simulated CAN nodes (JR3, CiA 402 drives), plant, operator, the HIL runners (DESIGN §8) and the
# evaluation report of recorded trials (DESIGN §3.6, docs/evaluation.md).
teleassist_module(hil_mocks DEPS teleassist::drivers teleassist::rt_core teleassist::config
  teleassist::ipc teleassist::classifier_service PRIVATE_DEPS fmt::fmt)
# report.cpp finds scripts/plot_report.py next to the installed program, else in the source tree.
target_compile_definitions(teleassist_hil_mocks PRIVATE
  TELEASSIST_PLOT_SCRIPT_SOURCE="${PROJECT_SOURCE_DIR}/scripts/plot_report.py"
  TELEASSIST_PLOT_SCRIPT_INSTALL_RELATIVE="${CMAKE_INSTALL_DATADIR}/teleassist/plot_report.py")

# teleassist-hil: the simulated nodes of a configuration on its shm: buses at 1 kHz (docs/hil.md).
add_executable(teleassist-hil app/teleassist_hil_main.cpp
  ${PROJECT_SOURCE_DIR}/ipc/tsan/dds_suppressions.cpp)
target_link_libraries(teleassist-hil PRIVATE teleassist::hil_mocks teleassist::config
  teleassist::ipc teleassist::ipc_dds
  teleassist_warnings CLI11::CLI11 fmt::fmt Threads::Threads)
