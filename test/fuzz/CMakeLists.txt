# Fuzz targets for every parser (DESIGN §11). Each target is a libFuzzer entry point:
# - always built as replay_<target> (any compiler) and run by CTest over its seed corpus plus
#   deterministic mutations, so CI exercises the targets on every run;
# - with Clang and -DTELEASSIST_FUZZ=ON also built as fuzz_<target> against libFuzzer for
#   open-ended fuzzing: build/fuzz/test/fuzz/fuzz_model_file test/fuzz/corpus/model_file

function(teleassist_fuzz_target name label)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(replay_${name} fuzz_${name}.cpp replay_driver.cpp)
  target_link_libraries(replay_${name} PRIVATE ${ARG_DEPS} teleassist_warnings)
  add_test(NAME fuzz_replay.${name}
           COMMAND replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} --mutations 400
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS "${label};fuzz")
  if(TELEASSIST_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
  endif()
endfunction()

teleassist_fuzz_target(config config DEPS teleassist::config)
teleassist_fuzz_target(model_file classifier DEPS teleassist::classifier_service)
teleassist_fuzz_target(sequences classifier DEPS teleassist::classifier_service)
teleassist_fuzz_target(jr3_frame drivers DEPS teleassist::drivers)
teleassist_fuzz_target(candump drivers DEPS teleassist::drivers)
teleassist_fuzz_target(shm_header drivers DEPS teleassist::drivers)
teleassist_fuzz_target(canopen_frame drivers DEPS teleassist::drivers)
