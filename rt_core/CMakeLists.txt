# Kinematics, gravity compensation, admittance control, assistance laws, agreement criterion and
# correction, safety supervisor, the control cycle and the RT runtime (DESIGN §4).
# Links only the RT-safe recognition part of classifier_service (feature extraction).
teleassist_module(rt_core DEPS teleassist::config teleassist::ipc teleassist::drivers
  teleassist::feature_extraction Eigen3::Eigen PRIVATE_DEPS fmt::fmt)

# The counting allocator (allocation_hook.hpp) for programs that report allocations after start
# (teleassist-rt, benchmarks). An object library, so its malloc/operator new replacements are
# always linked in; never part of teleassist::rt_core itself.
add_library(teleassist_counting_allocator OBJECT alloc_hook/counting_allocator.cpp)
add_library(teleassist::counting_allocator ALIAS teleassist_counting_allocator)
target_include_directories(teleassist_counting_allocator PRIVATE include)
target_link_libraries(teleassist_counting_allocator PRIVATE teleassist_warnings)

# Eigen's heap guard (Eigen::internal::set_is_malloc_allowed) for the allocation-free proofs of the
# RT path (test/rt_core/control_cycle_allocation_test.cpp). Its check is an eigen_assert, so it
# fires in builds without NDEBUG (debug/asan presets); the malloc counter covers every build.
# PRIVATE: the test files that use the guard define the macro themselves.
target_compile_definitions(teleassist_rt_core PRIVATE EIGEN_RUNTIME_NO_MALLOC)

# teleassist-rt: the real-time controller process (docs/cli.md, docs/cycle.md "Process wiring").
add_executable(teleassist-rt app/teleassist_rt_main.cpp
  ${PROJECT_SOURCE_DIR}/ipc/tsan/dds_suppressions.cpp)
target_link_libraries(teleassist-rt PRIVATE teleassist::rt_core teleassist::ipc
  teleassist::ipc_dds teleassist::counting_allocator teleassist::config teleassist_warnings
  CLI11::CLI11 fmt::fmt Threads::Threads)
