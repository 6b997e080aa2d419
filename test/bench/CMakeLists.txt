find_package(benchmark REQUIRED)
# One binary, teleassist side by side with GHMM on the same models and data (reported, not asserted).
add_executable(bench_hmm bench_hmm.cpp)
target_link_libraries(bench_hmm PRIVATE teleassist::classifier_service teleassist_ghmm teleassist_test_support
  teleassist_warnings benchmark::benchmark)

# RtLoop wake-up latency next to cyclictest (rt-tests) in the same run; the counting allocator
# makes it report allocations after start like teleassist-rt does.
add_executable(bench_rt_runtime bench_rt_runtime.cpp)
target_link_libraries(bench_rt_runtime PRIVATE teleassist::rt_core teleassist::counting_allocator
  fmt::fmt teleassist_warnings)
# CAN userspace buses: shm throughput and one-way latency between two processes (fork).
add_executable(bench_can_bus bench_can_bus.cpp)
target_link_libraries(bench_can_bus PRIVATE teleassist::drivers teleassist_warnings)
# IPC: the shm ring vs iceoryx (optional) vs a Cyclone DDS ping-pong, two processes each.
add_executable(bench_ipc bench_ipc.cpp)
target_link_libraries(bench_ipc PRIVATE teleassist::ipc teleassist::ipc_dds teleassist_msgs_c
  teleassist_warnings)
find_package(iceoryx_binding_c QUIET)
if(iceoryx_binding_c_FOUND)
  target_link_libraries(bench_ipc PRIVATE iceoryx_binding_c::iceoryx_binding_c)
  target_compile_definitions(bench_ipc PRIVATE TELEASSIST_HAVE_ICEORYX)
  message(STATUS "bench_ipc: with iceoryx ${iceoryx_binding_c_VERSION}")
else()
  message(STATUS "bench_ipc: iceoryx_binding_c not found, benchmark builds without iceoryx")
endif()
# ControlCycle::step() compute time, two 7-DOF Pandas and the 1-DOF device (reported, not asserted).
add_executable(bench_cycle bench_cycle.cpp)
target_include_directories(bench_cycle PRIVATE ${PROJECT_SOURCE_DIR}/test/rt_core)
target_compile_definitions(bench_cycle PRIVATE TELEASSIST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_cycle PRIVATE teleassist::rt_core teleassist::counting_allocator
  fmt::fmt teleassist_warnings)
# Lock-step simulation speed: one trial per shipped configuration, simulated vs wall time.
add_executable(bench_lockstep bench_lockstep.cpp)
target_compile_definitions(bench_lockstep PRIVATE TELEASSIST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_lockstep PRIVATE teleassist::hil_mocks fmt::fmt teleassist_warnings)
