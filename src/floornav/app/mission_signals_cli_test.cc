// `floornav mission` killed or interrupted mid-run, as a child process: after SIGKILL the last
// autosave loads (the map pair, the trajectory, the report marked incomplete) and no temporary
// file or unfinished MCAP file passes for an output; after SIGINT or SIGTERM the run writes its
// final files, finishes its MCAP file (left in FLOORNAV_MCAP_TEST_DIR for @mcap/core too) and
// exits with 128 + the signal. And the autosave does not change the run.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"
#include "floornav/foxglove/mcap_reader.h"
#include "floornav/mapping/map_io.h"

extern char** environ;

namespace floornav::app {
namespace {

namespace fs = std::filesystem;
using testing::ReadJson;
using testing::ReadTextFile;

// A long run (an exploration: nothing ends it soon) that autosaves every simulated second.
std::vector<std::string> LongMission(const std::string& dir) {
  std::vector<std::string> args;
  std::istringstream words(
      "mission --world office --explore --no-kidnap --timeout 300 --autosave 1 --no-progress");
  for (std::string word; words >> word;) args.push_back(word);
  args.insert(args.end(), {"--out", dir + "/out", "--mcap", dir + "/run.mcap"});
  return args;
}

// `floornav ARGS` started in the background, its stdout and stderr into files of `dir`.
class Child {
 public:
  Child(const std::string& dir, const std::vector<std::string>& args) : log_(dir + "/stderr.txt") {
    std::vector<std::string> argv_text{FLOORNAV_EXE};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, 1, (dir + "/stdout.txt").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&files, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, FLOORNAV_EXE, &files, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&files);
  }
  ~Child() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      Wait();
    }
  }
  bool started() const { return pid_ > 0; }
  bool Running() {
    if (status_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) status_ = status;
    return !status_;
  }
  void Signal(int signal) const { ::kill(pid_, signal); }
  int Wait() {
    if (!status_) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
      status_ = status;
    }
    return *status_;
  }
  std::string Stderr() const { return ReadTextFile(log_); }

 private:
  std::string log_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

// Waits (the child running) until DIR/out/report.json says at least `sim_time_s` simulated
// seconds. False when the child ended first or nothing came within a generous deadline (a
// hung run, not a slow one: the test asserts no time).
bool WaitForAutosave(Child& child, const std::string& dir, double sim_time_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  const std::string report = dir + "/out/report.json";
  while (std::chrono::steady_clock::now() < deadline && child.Running()) {
    if (fs::exists(report)) {
      const auto j = nlohmann::json::parse(ReadTextFile(report), nullptr, false);
      if (!j.is_discarded() && j.value("sim_time_s", 0.0) >= sim_time_s) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// The names in a folder.
std::set<std::string> Names(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

// The data rows of a trajectory.csv (after its header) and the time of the last one.
struct TrajectoryRows {
  std::size_t count = 0;
  double last_time_s = -1.0;
};
TrajectoryRows ReadTrajectory(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("time_s,phase,", 0), 0u) << line;
  TrajectoryRows rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++rows.count;
    rows.last_time_s = std::stod(line.substr(0, line.find(',')));
  }
  return rows;
}

// The map pair loads through the map loader, which refuses a YAML whose image is not its own.
void ExpectTheMapLoads(const std::string& out) {
  auto map = mapping::LoadRosMap(out + "/map.yaml");
  ASSERT_TRUE(map) << map.error().ToString();
  EXPECT_GT(map->width() * map->height(), 0);
}

TEST(MissionSignalsCliTest, KilledMidRunTheLastAutosaveLoadsAndNoTemporaryPassesForOutput) {
  floornav::testing::TempDir dir;
  Child child(dir.path(), LongMission(dir.path()));
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(WaitForAutosave(child, dir.path(), 3.0)) << child.Stderr();
  child.Signal(SIGKILL);
  const int status = child.Wait();
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;

  const std::string out = dir.File("out");
  // Only an autosave's files under their own names; anything else is a hidden temporary.
  for (const std::string& name : Names(out)) {
    SCOPED_TRACE(name);
    const std::set<std::string> saved{"map.yaml", "map.pgm", "trajectory.csv", "report.json"};
    EXPECT_TRUE(saved.contains(name) || name.starts_with(".")) << "an unexpected output";
  }
  ExpectTheMapLoads(out);
  const nlohmann::json report = ReadJson(out + "/report.json");
  EXPECT_EQ(report.at("complete"), false);
  EXPECT_TRUE(report.at("interrupted_by").is_null());
  EXPECT_EQ(report.at("world"), "office");
  const TrajectoryRows rows = ReadTrajectory(out + "/trajectory.csv");
  EXPECT_GT(rows.count, 10u);
  // Saved before the report in every autosave: never older than it (its last row is the cycle
  // before the report's instant).
  EXPECT_GE(rows.last_time_s + 0.1 + 1e-6, report.at("sim_time_s").get<double>());
  // The MCAP file was never finished: only its .part exists, never the final name.
  EXPECT_FALSE(fs::exists(dir.File("run.mcap")));
  EXPECT_TRUE(fs::exists(dir.File("run.mcap.part")));
}

// SIGINT and SIGTERM: the final files, the report saying which signal, a whole MCAP file.
void ExpectACleanStop(int signal, const std::string& name) {
  SCOPED_TRACE(name);
  floornav::testing::TempDir dir;
  Child child(dir.path(), LongMission(dir.path()));
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(WaitForAutosave(child, dir.path(), 1.0)) << child.Stderr();
  child.Signal(signal);
  const int status = child.Wait();
  ASSERT_TRUE(WIFEXITED(status)) << status << "\n" << child.Stderr();
  EXPECT_EQ(WEXITSTATUS(status), 128 + signal) << child.Stderr();

  const std::string out = dir.File("out");
  for (const char* file : {"map.yaml", "map.pgm", "map.png", "coverage.png", "trajectory.csv"})
    EXPECT_TRUE(fs::exists(out + "/" + file)) << file;
  ExpectTheMapLoads(out);
  const nlohmann::json report = ReadJson(out + "/report.json");
  EXPECT_EQ(report.at("complete"), true);
  EXPECT_EQ(report.at("interrupted_by"), name);
  ASSERT_EQ(report.at("phases").size(), 1u);
  EXPECT_EQ(report.at("phases")[0].at("reached"), false);
  EXPECT_GT(ReadTrajectory(out + "/trajectory.csv").count, 5u);

  const std::string mcap = dir.File("run.mcap");
  EXPECT_FALSE(fs::exists(mcap + ".part"));
  auto reader = foxglove::McapReader::Open(mcap);
  ASSERT_TRUE(reader) << reader.error().ToString();
  auto verified = (*reader)->Verify();
  EXPECT_TRUE(verified) << verified.error().ToString();
  ASSERT_TRUE((*reader)->summary().statistics);
  EXPECT_GT((*reader)->summary().statistics->message_count, 0u);
  // For @mcap/core (mcap_node_test), put in place whole.
  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  const fs::path kept = fs::path(FLOORNAV_MCAP_TEST_DIR) / ("mission_" + name + ".mcap");
  fs::copy_file(mcap, kept.string() + ".copying", fs::copy_options::overwrite_existing);
  fs::rename(kept.string() + ".copying", kept);
}

TEST(MissionSignalsCliTest, SigintWritesTheFinalFilesAndFinishesTheMcapFile) {
  ExpectACleanStop(SIGINT, "SIGINT");
}

TEST(MissionSignalsCliTest, SigtermWritesTheFinalFilesAndFinishesTheMcapFile) {
  ExpectACleanStop(SIGTERM, "SIGTERM");
}

// `floornav record` stopped by SIGINT: the frames so far, a whole MCAP file, exit 130.
TEST(MissionSignalsCliTest, RecordStoppedBySigintClosesItsRecordings) {
  floornav::testing::TempDir dir;
  Child child(dir.path(), {"record", "--world", "office", "--path", "3,7.5;18,7.5;18,2", "--out",
                           dir.File("rec"), "--mcap", dir.File("rec.mcap")});
  ASSERT_TRUE(child.started());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  while (child.Running() && std::chrono::steady_clock::now() < deadline &&
         ReadTextFile(dir.File("rec/frames.jsonl")).size() < 2000)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(child.Running()) << child.Stderr();
  child.Signal(SIGINT);
  const int status = child.Wait();
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 130) << child.Stderr();
  EXPECT_NE(ReadTextFile(dir.File("stdout.txt")).find("stopped by SIGINT"), std::string::npos);
  auto reader = foxglove::McapReader::Open(dir.File("rec.mcap"));
  ASSERT_TRUE(reader) << reader.error().ToString();
  auto verified = (*reader)->Verify();
  EXPECT_TRUE(verified) << verified.error().ToString();
}

// The same short run with and without autosaves: the same trajectory and report (but for
// the wall-clock fields).
TEST(MissionSignalsCliTest, TheAutosaveDoesNotChangeTheRun) {
  floornav::testing::TempDir dir;
  for (const char* period : {"0", "0.5"}) {
    auto r = testing::RunFloornav(FLOORNAV_EXE,
                                  std::string("mission --world office --goal room_se --no-kidnap "
                                              "--timeout 15 --no-progress --autosave ") +
                                      period + " --out " + dir.File(period));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(ReadTextFile(dir.File("0/trajectory.csv")),
            ReadTextFile(dir.File("0.5/trajectory.csv")));
  nlohmann::json off = ReadJson(dir.File("0/report.json"));
  nlohmann::json on = ReadJson(dir.File("0.5/report.json"));
  for (auto* j : {&off, &on}) {
    j->erase("wall_time_s");
    j->erase("median_cycle_ms");
  }
  EXPECT_EQ(off, on);
  EXPECT_EQ(on.at("complete"), true);
}

}  // namespace
}  // namespace floornav::app
