#teleassist — the offline tool(DESIGN §10) : one source file per command, the commands in
#commands.hpp. `teleassist simulate | eval` run the lock - step runner of hil_mocks(DESIGN §8).
add_executable(
    teleassist main.cpp check_config.cpp hmm.cpp can.cpp train.cpp report.cpp simulate.cpp eval.cpp)
    target_link_libraries(
        teleassist PRIVATE teleassist::classifier_service teleassist::config teleassist::drivers
            teleassist::hil_mocks teleassist_warnings CLI11::CLI11 fmt::fmt)
