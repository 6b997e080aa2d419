# Install rules for the robot control PC (docs/deploy.md), all in one place. Layout under the
# prefix (e.g. /opt/teleassist):
#   bin/                        teleassist, teleassist-classifier, teleassist-hil, teleassist-rt
#   etc/teleassist/             the shipped configurations, dds/ profiles and models/ next to them
#                               (the configs name both relative to their own file)
#   lib/systemd/system/         teleassist-rt, teleassist-classifier, teleassist-hil units
#   share/doc/teleassist/       README.md and docs/*.md
#   share/teleassist/           plot_report.py (the report plots of `teleassist report|eval`),
#                               udev/70-teleassist-can.rules (CAN interface names, docs/can.md)
# Components: programs, config, systemd, docs (`cmake --install B --component config`), and hil:
# teleassist-hil and its unit, for HIL benches only. A robot PC installs every component but hil
# (docs/deploy.md): the simulator must not be on the robot (docs/hil.md).

set(TELEASSIST_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING
    "systemd unit directory, relative to the install prefix")
# CPUAffinity= of the units: the housekeeping CPUs, i.e. every CPU but the isolated ones of the
# kernel command line. Only the RT thread runs on an isolated core, pinned by runtime.cpu_affinity
# of the config (docs/deploy.md "CPU isolation").
if(DEFINED TELEASSIST_RT_CPUS)
  # The old variable pinned the whole service onto the isolated core (every DDS and recorder
  # thread with the RT thread); an old build tree still has it in its cache.
  message(WARNING "TELEASSIST_RT_CPUS is ignored and removed from the cache: teleassist-rt.service "
          "runs on TELEASSIST_HOUSEKEEPING_CPUS (default 0-2), runtime.cpu_affinity pins only the "
          "RT thread (docs/deploy.md \"CPU isolation\")")
  unset(TELEASSIST_RT_CPUS CACHE)
endif()
set(TELEASSIST_HOUSEKEEPING_CPUS "0-2" CACHE STRING
    "CPUAffinity= of teleassist-rt.service: the CPUs not isolated for the RT thread")
set(TELEASSIST_CLASSIFIER_CPUS "0-2" CACHE STRING "CPUAffinity= of teleassist-classifier.service")
set(TELEASSIST_CONFIG_NAME "hard_drive.yaml" CACHE STRING
    "configuration (in etc/teleassist) the units start with")
set(TELEASSIST_MODELS_NAME "hard_drive.yaml" CACHE STRING
    "model file (in etc/teleassist/models) teleassist-classifier.service starts with")

set(TELEASSIST_HIL_CONFIG_NAME "hard_drive.yaml" CACHE STRING
    "HIL bench configuration (in etc/teleassist) teleassist-hil.service starts with")

set(_teleassist_programs teleassist teleassist-classifier)
install(TARGETS teleassist-hil RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT hil)
if(TARGET teleassist-rt)
  list(APPEND _teleassist_programs teleassist-rt)
endif()
install(TARGETS ${_teleassist_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        COMPONENT programs)
# teleassist finds it at <prefix>/share/teleassist (hil_mocks/CMakeLists.txt, docs/evaluation.md).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_report.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/teleassist COMPONENT programs)

set(_teleassist_confdir ${CMAKE_INSTALL_SYSCONFDIR}/teleassist)
file(GLOB _teleassist_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/*.yaml)
install(FILES ${_teleassist_configs} DESTINATION ${_teleassist_confdir} COMPONENT config)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/dds/ DESTINATION ${_teleassist_confdir}/dds
        COMPONENT config FILES_MATCHING PATTERN "*.xml")
# Only the model files; the generator script stays in the repository.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/models/ DESTINATION ${_teleassist_confdir}/models
        COMPONENT config FILES_MATCHING PATTERN "*.yaml")

# Persistent CAN interface names per arm and joint (docs/can.md): an example to fill in.
install(FILES ${PROJECT_SOURCE_DIR}/scripts/udev/70-teleassist-can.rules
        DESTINATION ${CMAKE_INSTALL_DATADIR}/teleassist/udev COMPONENT systemd)

file(GLOB _teleassist_docs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${_teleassist_docs}
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT docs)

# The units carry absolute paths, so they are configured at install time with the prefix of
# that install (`cmake --install B --prefix P` may differ from CMAKE_INSTALL_PREFIX), then
# installed with file(INSTALL), which honours DESTDIR and the install manifest.
set(_teleassist_units teleassist-classifier.service teleassist-hil.service)
if(TARGET teleassist-rt)
  list(APPEND _teleassist_units teleassist-rt.service)
endif()
foreach(_unit IN LISTS _teleassist_units)
  if(_unit STREQUAL "teleassist-hil.service")
    set(_component hil)
  else()
    set(_component systemd)
  endif()
  install(CODE "
    set(TELEASSIST_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
    if(NOT IS_ABSOLUTE \"\${TELEASSIST_PREFIX}\")
      get_filename_component(TELEASSIST_PREFIX \"\${TELEASSIST_PREFIX}\" ABSOLUTE)
    endif()
    set(TELEASSIST_BINDIR \"\${TELEASSIST_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
    set(TELEASSIST_CONFDIR \"\${TELEASSIST_PREFIX}/${_teleassist_confdir}\")
    set(TELEASSIST_CONFIG_NAME \"${TELEASSIST_CONFIG_NAME}\")
    set(TELEASSIST_MODELS_NAME \"${TELEASSIST_MODELS_NAME}\")
    set(TELEASSIST_HOUSEKEEPING_CPUS \"${TELEASSIST_HOUSEKEEPING_CPUS}\")
    set(TELEASSIST_HIL_CONFIG_NAME \"${TELEASSIST_HIL_CONFIG_NAME}\")
    set(TELEASSIST_CLASSIFIER_CPUS \"${TELEASSIST_CLASSIFIER_CPUS}\")
    configure_file(\"${PROJECT_SOURCE_DIR}/scripts/systemd/${_unit}.in\"
                   \"${PROJECT_BINARY_DIR}/systemd/${_unit}\" @ONLY)
    file(INSTALL DESTINATION \"\${TELEASSIST_PREFIX}/${TELEASSIST_SYSTEMD_UNITDIR}\"
         TYPE FILE PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ
         FILES \"${PROJECT_BINARY_DIR}/systemd/${_unit}\")
  " COMPONENT ${_component})
endforeach()
