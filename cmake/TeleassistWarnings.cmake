# Warning and sanitizer flags shared by every teleassist target.
add_library(teleassist_warnings INTERFACE)
target_compile_options(teleassist_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wdouble-promotion -Wformat=2
  -Wimplicit-fallthrough)
if(TELEASSIST_WERROR)
  target_compile_options(teleassist_warnings INTERFACE -Werror)
endif()

if(TELEASSIST_SANITIZE)
  string(REPLACE ";" "," _sanitizers "${TELEASSIST_SANITIZE}")
  add_compile_options(-fsanitize=${_sanitizers} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_sanitizers})
endif()

if(TELEASSIST_FUZZ)
  # Coverage instrumentation for the libraries too, so libFuzzer sees into the parsers.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# teleassist_module(NAME <module> [DEPS ...] [PRIVATE_DEPS ...] [EXCLUDE src-file ...]): one CMake
# library per module folder, public headers under <module>/include/teleassist/<module>/,
# sources under <module>/src/ (minus EXCLUDE, which another target of the folder builds).
function(teleassist_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS;EXCLUDE" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  foreach(_excluded IN LISTS ARG_EXCLUDE)
    list(REMOVE_ITEM _sources ${CMAKE_CURRENT_SOURCE_DIR}/src/${_excluded})
  endforeach()
  if(NOT _sources)  # a module that is headers only (so far)
    add_library(teleassist_${name} INTERFACE)
    target_include_directories(teleassist_${name} INTERFACE
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
    target_link_libraries(teleassist_${name} INTERFACE ${ARG_DEPS})
    add_library(teleassist::${name} ALIAS teleassist_${name})
    return()
  endif()
  add_library(teleassist_${name} ${_sources})
  add_library(teleassist::${name} ALIAS teleassist_${name})
  target_include_directories(teleassist_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # The warnings are the project's own: not part of the installed targets' interface.
  target_link_libraries(teleassist_${name} PUBLIC ${ARG_DEPS}
    PRIVATE $<BUILD_INTERFACE:teleassist_warnings> ${ARG_PRIVATE_DEPS})
  target_compile_features(teleassist_${name} PUBLIC cxx_std_20)
  # Installed as teleassist::<module> (cmake/TeleassistPackage.cmake).
  set_target_properties(teleassist_${name} PROPERTIES EXPORT_NAME ${name})
endfunction()
