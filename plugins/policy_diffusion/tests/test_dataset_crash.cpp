// Crash-safe appends (src/hdf5_undo.hpp): a process killed at any moment
// of an append leaves a dataset that reads as it was before that append.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <thread>

#include "amflow/policy/dataset.hpp"
#include "hdf5_undo.hpp"

using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {

fs::path temp(const std::string& name) {
  const auto d = fs::temp_directory_path() / "amflow-tests" / "policy_dataset_crash";
  fs::create_directories(d);
  const auto p = d / name;
  fs::remove(p);
  fs::remove(detail::undo_journal_path(p.string()));
  return p;
}

// A demo whose every value depends on its seed (so a mix-up shows).
Demo make_demo(int T, int side, std::uint64_t seed) {
  Demo d;
  d.height = d.width = side;
  d.seed = seed;
  d.success = true;
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  for (int k = 0; k < T * side * side * 3; ++k) d.rgb.push_back(static_cast<std::uint8_t>(rng()));
  for (int k = 0; k < T; ++k) {
    for (int i = 0; i < 3; ++i) d.eef_pos.push_back(static_cast<float>(seed) + 0.1f * k + i);
    // The identity: it passes the file's rotation vector exactly.
    d.eef_rot6d.insert(d.eef_rot6d.end(), {1, 0, 0, 0, 1, 0});
    d.gripper_width.push_back(0.02f + 0.0001f * k);
    d.timestamp.push_back(0.1 * k);
    for (int i = 0; i < 3; ++i) d.actions.push_back(0.5f * k + 0.25f * i);
    d.actions.insert(d.actions.end(), {1, 0, 0, 0, 1, 0});
    d.actions.push_back(0.01f * k);
  }
  return d;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Every demo read is the one appended with that index (seed = index).
void expect_prefix(const std::vector<Demo>& got, int T, int side) {
  for (std::size_t i = 0; i < got.size(); ++i) {
    const Demo want = make_demo(T, side, i);
    ASSERT_EQ(got[i].seed, i);
    EXPECT_EQ(got[i].rgb, want.rgb) << "demo " << i;
    EXPECT_EQ(got[i].eef_pos, want.eef_pos) << "demo " << i;
    EXPECT_EQ(got[i].actions, want.actions) << "demo " << i;
  }
}

}  // namespace

// The driver's hook ends a child process at its n-th write or journal
// record, for n = 1, 2, ... until an append completes: after each such
// death the next read rolls the file back to the same bytes as before.
TEST(DatasetCrashSafety, AnAppendEndedAtEveryStepRollsBackToTheSameBytes) {
  const fs::path path = temp("every_step.h5");
  for (std::uint64_t s = 0; s < 2; ++s) append_demo(path.string(), make_demo(5, 8, s));
  const std::string before = bytes_of(path);
  int crashed = 0, unreadable_without_journal = 0;
  bool completed = false;
  for (int n = 1; n < 2000 && !completed; ++n) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      detail::crash_after_driver_steps(n);
      try {
        append_demo(path.string(), make_demo(5, 8, 2));
      } catch (...) {
        _exit(3);
      }
      _exit(0);
    }
    int st = 0;
    ASSERT_EQ(waitpid(pid, &st, 0), pid);
    ASSERT_TRUE(WIFEXITED(st)) << "step " << n;
    if (WEXITSTATUS(st) == 0) {
      completed = true;
      break;
    }
    ASSERT_EQ(WEXITSTATUS(st), 99) << "step " << n;
    ++crashed;
    const std::string journal = detail::undo_journal_path(path.string());
    ASSERT_TRUE(fs::exists(journal)) << "step " << n;
    {
      // What the file would be without the journal (counted, not asserted:
      // it is libhdf5's behaviour, not ours).
      fs::rename(journal, journal + ".aside");
      try {
        read_demos(path.string());
      } catch (const std::runtime_error&) {
        ++unreadable_without_journal;
      }
      fs::rename(journal + ".aside", journal);
    }
    const auto demos = read_demos(path.string());  // rolls back
    EXPECT_FALSE(fs::exists(detail::undo_journal_path(path.string())));
    ASSERT_EQ(demos.size(), 2u) << "step " << n;
    expect_prefix(demos, 5, 8);
    ASSERT_EQ(bytes_of(path), before) << "the rollback after step " << n << " left other bytes";
  }
  ASSERT_TRUE(completed);
  EXPECT_GT(crashed, 10);  // an append has that many steps at least
  const auto demos = read_demos(path.string());
  ASSERT_EQ(demos.size(), 3u);
  expect_prefix(demos, 5, 8);
  std::printf(
      "an append of 5 samples had %d steps, each one a death rolled back; without the journal "
      "%d of them would have left the whole file unreadable\n",
      crashed, unreadable_without_journal);
}

// A process appending demos one after another, killed with SIGKILL at 25
// random moments (seeded): every demo appended before the kill reads back
// unchanged, in order, and collecting goes on from there.
TEST(DatasetCrashSafety, SigkillAtRandomMomentsKeepsEveryDemoSavedBefore) {
  const fs::path path = temp("sigkill.h5");
  constexpr int kT = 30, kSide = 24;
  std::mt19937 rng(15);
  std::size_t have = 0;
  int killed_mid_append = 0;
  // 25 kills, and more (up to 200) until the file holds 3 demos: on a
  // loaded machine 25 windows saved as few as 2 (the next two assertions
  // need demos to check).
  int round = 0;
  for (; round < 25 || (have < 3 && round < 200); ++round) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      try {
        std::size_t n = fs::exists(path) ? read_demos(path.string()).size() : 0;
        for (;; ++n) append_demo(path.string(), make_demo(kT, kSide, n));
      } catch (...) {
        _exit(3);
      }
    }
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int>(20'000, 120'000)(rng)));
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    int st = 0;
    ASSERT_EQ(waitpid(pid, &st, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(st)) << "the appending process ended by itself in round " << round;
    if (fs::exists(detail::undo_journal_path(path.string()))) ++killed_mid_append;
    if (!fs::exists(path)) continue;  // killed while making the first file
    const auto demos = read_demos(path.string());
    ASSERT_GE(demos.size(), have) << "round " << round << " lost demos";
    expect_prefix(demos, kT, kSide);
    have = demos.size();
  }
  std::printf("%d kills, %d of them during an append (journal left), %zu demos kept\n", round,
              killed_mid_append, have);
  // How many demos 25 windows of 20-120 ms hold depends on the machine (each
  // round first reads the whole file, in the read check's child process and
  // again in its own): 2 to 24 on loaded 2-core CI runs, 30 and more on a
  // quiet one. What is asserted is that none was lost (above), that there
  // were demos to lose, and that kills landed in the appends.
  EXPECT_GE(have, 3u);
  EXPECT_GT(killed_mid_append, 0);  // the test reached the moment that matters
}

// A reader does not roll back an append that a living process is making:
// it says so; once that process is gone, the read rolls the append back.
TEST(DatasetCrashSafety, AnAppendInProgressIsReportedNotRolledBack) {
  const fs::path path = temp("in_progress.h5");
  append_demo(path.string(), make_demo(3, 4, 0));
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    H5::Exception::dontPrint();
    const hid_t fapl = detail::undo_fapl();
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
    const char c = f >= 0 ? 'y' : 'n';
    if (write(fds[1], &c, 1) != 1) _exit(4);
    pause();  // holds the journal's lock until killed
    _exit(0);
  }
  close(fds[1]);
  char c = 0;
  ASSERT_EQ(read(fds[0], &c, 1), 1);
  close(fds[0]);
  ASSERT_EQ(c, 'y');
  try {
    read_demos(path.string());
    ADD_FAILURE() << "read an file another process is appending to";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(
        e.what(), std::regex("dataset '.*in_progress.h5': another process is appending to it")))
        << e.what();
  }
  EXPECT_THROW(append_demo(path.string(), make_demo(3, 4, 1)), std::runtime_error);
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  const auto demos = read_demos(path.string());
  ASSERT_EQ(demos.size(), 1u);
  EXPECT_EQ(append_demo(path.string(), make_demo(3, 4, 1)), "demo_1");
  EXPECT_EQ(read_demos(path.string()).size(), 2u);
}

// A damaged journal is not applied: a located error, the file untouched.
TEST(DatasetCrashSafety, AJournalWithoutAValidHeaderIsAnError) {
  const fs::path path = temp("bad_journal.h5");
  append_demo(path.string(), make_demo(3, 4, 0));
  const std::string before = bytes_of(path);
  {
    std::ofstream j(detail::undo_journal_path(path.string()), std::ios::binary);
    j << "not a journal";
  }
  try {
    read_demos(path.string());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("bad_journal.h5.undo' has no valid header")))
        << e.what();
  }
  EXPECT_EQ(bytes_of(path), before);
}

// A new dataset appears whole or not at all: it is written under a private
// name and renamed.
TEST(DatasetCrashSafety, ANewFileIsRenamedIntoPlaceWhole) {
  const fs::path path = temp("fresh.h5");
  EXPECT_EQ(append_demo(path.string(), make_demo(3, 4, 0)), "demo_0");
  for (const auto& e : fs::directory_iterator(path.parent_path()))
    EXPECT_EQ(e.path().string().find("fresh.h5.tmp-"), std::string::npos) << e.path();
  EXPECT_EQ(read_demos(path.string()).size(), 1u);
}
