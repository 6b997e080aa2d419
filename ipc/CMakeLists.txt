# teleassist::ipc — message types, shared-memory event stream, mailboxes, label gate (RT side:
# no DDS). teleassist::ipc_dds — the DDS types generated from idl/ and the thin C++ wrappers
# (non-RT threads and processes only), on Cyclone DDS's C API.
teleassist_module(ipc DEPS teleassist::config Threads::Threads
  EXCLUDE dds.cpp dds_event_stream.cpp)

find_package(CycloneDDS 0.10 REQUIRED)
idlc_generate(TARGET teleassist_msgs_idl DEFAULT_EXTENSIBILITY final
  FILES idl/TaskLabel.idl idl/ThresholdUpdate.idl idl/RtStatus.idl idl/OperatorInput.idl
    idl/FeatureEvent.idl idl/SignalSample.idl)

# The generated C types in their own library, without the (C++-only) teleassist_warnings.
get_target_property(_idl_sources teleassist_msgs_idl INTERFACE_SOURCES)
add_library(teleassist_msgs_c STATIC ${_idl_sources})
add_dependencies(teleassist_msgs_c teleassist_msgs_idl_generate)
target_include_directories(teleassist_msgs_c PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(teleassist_msgs_c PUBLIC CycloneDDS::ddsc)
set_target_properties(teleassist_msgs_c PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(teleassist_ipc_dds src/dds.cpp src/dds_event_stream.cpp)
add_library(teleassist::ipc_dds ALIAS teleassist_ipc_dds)
target_include_directories(teleassist_ipc_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleassist_ipc_dds PUBLIC teleassist::ipc CycloneDDS::ddsc
  PRIVATE teleassist_msgs_c teleassist_warnings)
target_compile_features(teleassist_ipc_dds PUBLIC cxx_std_20)
# The shipped loopback profile (DESIGN §6: nothing leaves the host by default).
target_compile_definitions(teleassist_ipc_dds PRIVATE
  TELEASSIST_DDS_LOOPBACK_PROFILE="${PROJECT_SOURCE_DIR}/config/dds/cyclonedds-loopback.xml")
