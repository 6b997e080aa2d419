find_package(benchmark REQUIRED)
# One binary, teleassist side by side with GHMM on the same models and data (reported, not asserted).
add_executable(bench_hmm bench_hmm.cpp)
target_link_libraries(bench_hmm PRIVATE teleassist::classifier_service teleassist_ghmm teleassist_test_support
  teleassist_warnings benchmark::benchmark)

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
