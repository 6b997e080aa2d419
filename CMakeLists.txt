cmake_minimum_required(VERSION 3.25)
project(teleassist VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Hard-real-time controller for computer-assisted haptic teleoperation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Warnings as errors: the presets and CI turn it on; a plain `cmake -S . -B build` build does not
# fail on a new compiler's new warning.
option(TELEASSIST_WERROR "Treat warnings as errors" OFF)
option(TELEASSIST_BUILD_TESTS "Build the unit tests" ON)
option(TELEASSIST_BUILD_BENCHMARKS "Build the benchmarks (needs Google Benchmark and GHMM)" ON)
set(TELEASSIST_SANITIZE "" CACHE STRING "Sanitizers: '', 'address;undefined' or 'thread'")
option(TELEASSIST_FUZZ "Build libFuzzer binaries of the parsers (needs Clang)" OFF)

include(cmake/TeleassistWarnings.cmake)
include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(config)
add_subdirectory(classifier_service)
add_subdirectory(ipc)
add_subdirectory(drivers)
add_subdirectory(rt_core)
add_subdirectory(hil_mocks)
add_subdirectory(tools)

if(TELEASSIST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

# Install rules of every program, the configs, DDS profiles, models, docs and systemd units.
include(cmake/TeleassistInstall.cmake)
# The libraries, headers and the CMake package `teleassist` for integrators.
include(cmake/TeleassistPackage.cmake)
