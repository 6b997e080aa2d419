# yaml-cpp is public because teleassist/config/yaml_reader.hpp wraps YAML::Node (the model-file
# reader in classifier_service reuses it); every other public header is free of yaml-cpp types.
teleassist_module(config DEPS Eigen3::Eigen yaml-cpp PRIVATE_DEPS fmt::fmt)
target_compile_definitions(teleassist_config PUBLIC
  $<BUILD_INTERFACE:TELEASSIST_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}">)
