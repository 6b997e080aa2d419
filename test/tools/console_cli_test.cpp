// `teleassist console` as a user starts it wrongly: bad options, a configuration whose accepted
// writer is not a console (its keys would be ignored), no terminal. The console itself, in a
// terminal against a HIL run, is tools.console_tmux (console_tmux_test.sh).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_fixture.hpp"

namespace teleassist::app {
namespace {

using ::testing::HasSubstr;

class ConsoleCli : public test::CliTest {
 protected:
  ConsoleCli() : CliTest(TELEASSIST_CLI " console") {}
  // The shipped 1-DOF config (accepting teleassist-hil) with `writer` as safety.console_writer.
  std::string config(const std::string& writer) const {
    std::string text = test::slurp(std::filesystem::path(TELEASSIST_SOURCE_DIR) /
                                   "config/sliding_object_1dof.yaml");
    text = test::replace_all(text, "console_writer: teleassist-hil", "console_writer: " + writer);
    const std::string dir = std::string(TELEASSIST_SOURCE_DIR) + "/config/";
    text = test::replace_all(text, "profile: dds/", "profile: " + dir + "dds/");
    text = test::replace_all(text, "models: models/", "models: " + dir + "models/");
    return write("console.yaml", text).string();
  }
};

TEST_F(ConsoleCli, AConfigurationThatAcceptsAnotherWriterIsRefused) {
  const auto r = run("--config " + config("teleassist-hil"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("safety.console_writer is 'teleassist-hil'"));
  EXPECT_THAT(r.err, HasSubstr("set safety.console_writer: teleassist-console"));
}

TEST_F(ConsoleCli, WithoutATerminalItSaysHowToGetOne) {
  const auto r = run("--config " + config("teleassist-console"));  // stdin is /dev/null
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("needs a terminal"));
  EXPECT_THAT(r.err, HasSubstr("ssh -t"));
}

TEST_F(ConsoleCli, BadOptionsAreBadInput) {
  const std::string c = config("teleassist-console");
  const auto windows = run("--config " + c + " --deadman-first-window-ms 100");
  EXPECT_EQ(windows.exit_code, 2);
  EXPECT_THAT(windows.err, HasSubstr("--deadman-first-window-ms 100"));
  const auto rate = run("--config " + c + " --publish-rate-hz 1");
  EXPECT_EQ(rate.exit_code, 2);
  EXPECT_THAT(rate.err, HasSubstr("--publish-rate-hz: expected 10 to 1000 Hz, got 1"));
  const auto missing = run("--config " + (dir_ / "missing.yaml").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("missing.yaml"));
}

TEST_F(ConsoleCli, HelpNamesTheKeys) {
  const auto r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("hold SPACE for the deadman"));
  EXPECT_THAT(r.out, HasSubstr("e = E-stop"));
}

}  // namespace
}  // namespace teleassist::app
