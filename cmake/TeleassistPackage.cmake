# The libraries for integrators (docs/deploy.md "Using the libraries"): `cmake --install B`
# (component `development`) installs the static module libraries, their public headers and
# the CMake package `teleassist`, so another project can
#   find_package(teleassist 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE teleassist::classifier_service)
# Not installed: the DDS parts (teleassist_ipc_dds, teleassist_classifier_process; they need
# the idlc-generated types) and the test-only counting allocator.

set(_teleassist_libraries teleassist_config teleassist_ipc teleassist_feature_extraction
    teleassist_classifier_service teleassist_drivers teleassist_rt_core teleassist_hil_mocks)
set(_teleassist_cmakedir ${CMAKE_INSTALL_LIBDIR}/cmake/teleassist)

install(TARGETS ${_teleassist_libraries} EXPORT teleassistTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(_module config ipc classifier_service drivers rt_core hil_mocks)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_module}/include/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
endforeach()
install(EXPORT teleassistTargets NAMESPACE teleassist:: DESTINATION ${_teleassist_cmakedir}
        COMPONENT development)

include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/teleassistConfig.cmake.in
  ${PROJECT_BINARY_DIR}/teleassistConfig.cmake INSTALL_DESTINATION ${_teleassist_cmakedir})
# 0.x: a minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/teleassistConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/teleassistConfig.cmake
        ${PROJECT_BINARY_DIR}/teleassistConfigVersion.cmake
        DESTINATION ${_teleassist_cmakedir} COMPONENT development)
