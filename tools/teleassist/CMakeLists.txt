# teleassist — the offline tool (DESIGN §10): one source file per command, the commands in
# commands.hpp. `teleassist simulate | eval` run the lock-step runner of hil_mocks (DESIGN §8).
# The operator console's logic and the preflight checks are a library of their own, so that
# test/tools can test them without a terminal, a robot PC or DDS.
add_library(teleassist_tool_checks STATIC console_model.cpp preflight_checks.cpp)
target_include_directories(teleassist_tool_checks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleassist_tool_checks PUBLIC teleassist::rt_core teleassist::config
  teleassist::ipc PRIVATE teleassist::drivers teleassist::ipc_dds teleassist::classifier_service
  teleassist_warnings fmt::fmt)

add_executable(teleassist main.cpp check_config.cpp hmm.cpp can.cpp train.cpp report.cpp
  simulate.cpp eval.cpp operator_options.cpp console.cpp preflight.cpp)
target_link_libraries(teleassist PRIVATE teleassist_tool_checks teleassist::classifier_service
  teleassist::config teleassist::drivers teleassist::hil_mocks teleassist::ipc_dds
  teleassist_warnings CLI11::CLI11 fmt::fmt)
