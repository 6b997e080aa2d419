find_package(GTest REQUIRED)
include(GoogleTest)

# GHMM is the reference HMM implementation (tests and benchmarks only). Debian's libghmm
# needs ATLAS-only LAPACK symbols at link time and -rdynamic (DESIGN §11).
find_library(GHMM_LIBRARY ghmm REQUIRED)
find_path(GHMM_INCLUDE_DIR ghmm/ghmm.h REQUIRED)
add_library(teleassist_ghmm INTERFACE)
target_include_directories(teleassist_ghmm INTERFACE ${GHMM_INCLUDE_DIR})
target_link_libraries(teleassist_ghmm INTERFACE ${GHMM_LIBRARY} teleassist_ghmm_stubs)
target_link_options(teleassist_ghmm INTERFACE -rdynamic)
add_library(teleassist_ghmm_stubs STATIC support/ghmm_lapack_stubs.c)

# Test support: AllocationCounter over the project's counting allocator (the replacement
# malloc/operator new that teleassist-rt links too), LoopbackCanPort and other doubles.
add_library(teleassist_test_support STATIC support/alloc_counter.cpp
  ${PROJECT_SOURCE_DIR}/rt_core/alloc_hook/counting_allocator.cpp)
target_include_directories(teleassist_test_support PUBLIC support
  PRIVATE ${PROJECT_SOURCE_DIR}/rt_core/include)
target_link_libraries(teleassist_test_support PUBLIC teleassist::drivers PRIVATE teleassist_warnings)

# teleassist_module_tests(<module> [DEPS ...]): all test/<module>/*.cpp in one GoogleTest
# executable; every test is labelled with its module so `ctest -L <module>` runs it.
function(teleassist_module_tests module)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _sources)
    return()
  endif()
  add_executable(test_${module} ${_sources})
  target_link_libraries(test_${module} PRIVATE ${ARG_DEPS} teleassist_test_support
    teleassist_warnings GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(test_${module} PRIVATE
    TELEASSIST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TELEASSIST_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TELEASSIST_CLI="$<TARGET_FILE:teleassist>")
  add_dependencies(test_${module} teleassist)
  gtest_discover_tests(test_${module} PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
endfunction()

teleassist_module_tests(config DEPS teleassist::config yaml-cpp)
teleassist_module_tests(classifier DEPS teleassist::classifier_service teleassist_ghmm
  teleassist::ipc_dds)
# service_process_test runs the real classifier process.
target_compile_definitions(test_classifier PRIVATE
  TELEASSIST_CLASSIFIER_CLI="$<TARGET_FILE:teleassist-classifier>")
add_dependencies(test_classifier teleassist-classifier)
teleassist_module_tests(drivers DEPS teleassist::drivers)
teleassist_module_tests(rt_core DEPS teleassist::rt_core)
teleassist_module_tests(hil_mocks DEPS teleassist::hil_mocks teleassist::ipc_dds)
teleassist_module_tests(ipc DEPS teleassist::ipc teleassist::ipc_dds teleassist::feature_extraction)
# The operator console's logic and the preflight checks of the teleassist tool.
teleassist_module_tests(tools DEPS teleassist_tool_checks)
# The two-process HIL tests run the real teleassist-hil binary.
target_compile_definitions(test_hil_mocks PRIVATE TELEASSIST_HIL="$<TARGET_FILE:teleassist-hil>")
add_dependencies(test_hil_mocks teleassist-hil)
# rt_process_test.cpp runs the real teleassist-rt against teleassist-hil.
target_compile_definitions(test_hil_mocks PRIVATE TELEASSIST_RT="$<TARGET_FILE:teleassist-rt>")
add_dependencies(test_hil_mocks teleassist-rt)
# system_process_test.cpp runs all three processes.
target_compile_definitions(test_hil_mocks PRIVATE
  TELEASSIST_CLASSIFIER="$<TARGET_FILE:teleassist-classifier>")
add_dependencies(test_hil_mocks teleassist-classifier)

# Under TSan, the reports inside the uninstrumented libddsc are suppressed (ipc/tsan).
foreach(_dds_tests test_ipc test_classifier test_hil_mocks)
  target_sources(${_dds_tests} PRIVATE ${PROJECT_SOURCE_DIR}/ipc/tsan/dds_suppressions.cpp)
endforeach()

add_subdirectory(fuzz)

# cmake --install into a temporary prefix: files, unit limits, systemd-analyze verify (docs/deploy.md).
add_test(NAME deploy.install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/install_test.sh
         ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR} $<TARGET_EXISTS:teleassist-rt>)
set_tests_properties(deploy.install PROPERTIES LABELS deploy)
# Another project builds against an install tree: find_package(teleassist), a library target.
add_test(NAME deploy.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/consumer_test.sh
         ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.consumer PROPERTIES LABELS deploy)

if(TELEASSIST_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Repository-wide formatting check (clang-tidy is run by scripts/lint.sh; too slow for every run).
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME lint.clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/lint.sh --format-only
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(lint.clang_format PROPERTIES LABELS lint)
endif()

# The PREEMPT_RT VM (scripts/kernel_test.sh) and the classifier in a second network namespace
# (scripts/netns_test.sh): docs/deploy.md "Before first use". Both find the programs through
# programs.env, both exit 77 (skipped, with the reason) where they cannot run at all. They load
# both cores (qemu TCG; three processes at 1 kHz), so they run alone.
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/programs.env CONTENT
"TELEASSIST_RT=$<TARGET_FILE:teleassist-rt>
TELEASSIST_HIL=$<TARGET_FILE:teleassist-hil>
TELEASSIST_CLASSIFIER=$<TARGET_FILE:teleassist-classifier>
TELEASSIST_CLI=$<TARGET_FILE:teleassist>
TELEASSIST_TEST_DRIVERS=$<TARGET_FILE:test_drivers>
")
add_test(NAME kernel.preempt_rt_vm COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/kernel_test.sh
         --programs ${CMAKE_CURRENT_BINARY_DIR}/programs.env)
set_tests_properties(kernel.preempt_rt_vm PROPERTIES LABELS kernel SKIP_RETURN_CODE 77
                     TIMEOUT 900 RUN_SERIAL TRUE)
add_test(NAME netns.remote_classifier COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/netns_test.sh
         --programs ${CMAKE_CURRENT_BINARY_DIR}/programs.env)
set_tests_properties(netns.remote_classifier PROPERTIES LABELS netns SKIP_RETURN_CODE 77
                     TIMEOUT 300 RUN_SERIAL TRUE)
# `teleassist console` in tmux against teleassist-hil + teleassist-rt (issue 17): holds the
# deadman, shows an E-stop stop's cause and a refused recovery, recovers. Exit 77 without tmux.
add_test(NAME tools.console_tmux COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/console_tmux_test.sh
         ${CMAKE_CURRENT_BINARY_DIR}/programs.env)
set_tests_properties(tools.console_tmux PROPERTIES LABELS tools SKIP_RETURN_CODE 77 TIMEOUT 240)
# The options soak.sh and timing_report.sh share (scripts/lib/run_options.sh): bad ones exit 2.
add_test(NAME tools.script_options COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/script_options_test.sh)
set_tests_properties(tools.script_options PROPERTIES LABELS tools)
# The endurance run (scripts/soak.sh, docs/timing.md "Endurance"): its checks flag bad data
# (soak.checks), and 60 s of the three processes with every kind of fault injected once
# (soak.60s; the hour is `scripts/soak.sh`). Three processes at 1 kHz and cyclictest: alone.
add_test(NAME soak.checks COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/soak.py --self-test)
set_tests_properties(soak.checks PROPERTIES LABELS soak)
add_test(NAME soak.60s COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --seconds 60
         --build ${PROJECT_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/soak60)
set_tests_properties(soak.60s PROPERTIES LABELS soak TIMEOUT 180 RUN_SERIAL TRUE)
