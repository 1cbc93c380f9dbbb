// convoy-record with its record on a full disk (a symlink to /dev/full: the first write that
// reaches the OS fails with ENOSPC): it says which file and why on stderr (which the launcher
// captures and prints on a death), publishes the cause as an io_error run event, and exits 1.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/msg/convoy.h"

extern "C" char** environ;

namespace convoy {
namespace {

namespace fs = std::filesystem;

std::uint32_t TestDomainId() {
  static const dds::DomainClaim claim =
      dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// The run events on the domain, as the plant and the launcher see them.
class EventListener {
 public:
  EventListener() {
    dds::ParticipantConfig config;
    config.domain_id = TestDomainId();
    config.profiles_file = dds::ResolveProfilesFile();
    config.participant_profile = dds::kDefaultParticipantProfile;
    config.name = "test-events";
    participant_ = std::make_unique<dds::Participant>(config);
    dds::Reader<msg::RunEvent>::Options options;
    options.on_sample = [this](const msg::RunEvent& sample, const dds::SampleMeta&) {
      std::string why;
      if (auto event = convert::FromMsg(sample, &why)) {
        std::lock_guard lock(mutex_);
        events_.push_back(*event);
      }
    };
    reader_ = std::make_unique<dds::Reader<msg::RunEvent>>(*participant_, std::move(options));
  }
  ~EventListener() { reader_.reset(); }
  std::vector<domain::RunEvent> events() {
    std::lock_guard lock(mutex_);
    return events_;
  }

 private:
  std::mutex mutex_;
  std::vector<domain::RunEvent> events_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::RunEvent>> reader_;
};

TEST(RecordIo, RecordOnAFullDiskIsReportedOnStderrAndAsAnEventAndExitsOne) {
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_recorder_io_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path record = dir / "run.record";
  fs::create_symlink("/dev/full", record);
  EventListener listener;

  const std::vector<std::string> args = {std::string(CONVOY_BIN_DIR) + "/convoy-record",
                                         "--scenario",
                                         std::string(CONVOY_SCENARIO_DIR) + "/paper-sim.pbtxt",
                                         "--out",
                                         record.string(),
                                         "--domain",
                                         std::to_string(TestDomainId())};
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const fs::path stderr_path = dir / "record.stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), domain::ExitCode::kRunFailed);

  const std::string cause = record.string() + ": No space left on device";
  const std::string stderr_text = ReadText(stderr_path);
  EXPECT_NE(stderr_text.find("convoy-record: "), std::string::npos) << stderr_text;
  EXPECT_NE(stderr_text.find(cause), std::string::npos) << stderr_text;

  // The event, published before the exit (reliable: acknowledged, or given up after 5 s to
  // match and 3 s to be acknowledged).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  std::vector<domain::RunEvent> io_errors;
  while (io_errors.empty() && std::chrono::steady_clock::now() < deadline) {
    for (const domain::RunEvent& e : listener.events()) {
      if (e.kind == domain::EventKind::kIoError) io_errors.push_back(e);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(io_errors.size(), 1u) << stderr_text;
  EXPECT_NE(io_errors[0].detail.find("convoy-record: "), std::string::npos) << io_errors[0].detail;
  EXPECT_NE(io_errors[0].detail.find(cause), std::string::npos) << io_errors[0].detail;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace convoy
