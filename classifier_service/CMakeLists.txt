# The RT-safe part that rt_core links (DESIGN §2: never the HMM trainer): feature extraction.
add_library(teleassist_feature_extraction src/feature_extraction.cpp)
add_library(teleassist::feature_extraction ALIAS teleassist_feature_extraction)
target_include_directories(teleassist_feature_extraction PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(teleassist_feature_extraction PUBLIC teleassist::config
  PRIVATE $<BUILD_INTERFACE:teleassist_warnings>)
target_compile_features(teleassist_feature_extraction PUBLIC cxx_std_20)
set_target_properties(teleassist_feature_extraction PROPERTIES EXPORT_NAME feature_extraction)

teleassist_module(classifier_service DEPS teleassist::config teleassist::feature_extraction
  teleassist::ipc Eigen3::Eigen PRIVATE_DEPS yaml-cpp fmt::fmt
  EXCLUDE feature_extraction.cpp classifier_process.cpp)

# The classifier process [DESIGN §7] as a library (config, scheduling, DDS source and output
# around run_service_loop()); the one part of the module that needs Cyclone DDS.
add_library(teleassist_classifier_process src/classifier_process.cpp)
add_library(teleassist::classifier_process ALIAS teleassist_classifier_process)
target_link_libraries(teleassist_classifier_process PUBLIC teleassist::classifier_service
  PRIVATE teleassist::ipc_dds teleassist_warnings fmt::fmt)

# The program: event stream in, TaskLabel / ThresholdUpdate out over DDS; main() parses options.
add_executable(teleassist-classifier app/teleassist_classifier_main.cpp
  ${PROJECT_SOURCE_DIR}/ipc/tsan/dds_suppressions.cpp)
target_link_libraries(teleassist-classifier PRIVATE teleassist::classifier_process
  teleassist::config teleassist_warnings CLI11::CLI11)
