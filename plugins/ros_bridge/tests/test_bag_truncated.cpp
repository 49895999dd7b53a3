// Bags cut off mid-recording, read by BagReader as their whole chunks: what it
// reads and what it says is lost, checked against an independent account of
// the same file (bag_layout.py: python3-rosbag's index of the whole bag and
// `rosbag reindex` of the cut copy) and against the whole bag read through
// its index; and the cuts that leave nothing to read, as located errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "amflow/ros_bridge/bag.hpp"
#include "error_of.hpp"
#include "recording_bag.hpp"

namespace amflow::ros_bridge {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const test::TempRoot kRoot("amflow_bag_truncated_");

const char* compression_name(BagCompression c) {
  return c == BagCompression::kLz4 ? "lz4" : c == BagCompression::kBz2 ? "bz2" : "none";
}

// recording() of each compression, written once per test binary.
const fs::path& recording(BagCompression c) {
  static std::map<BagCompression, fs::path> paths;
  auto [it, fresh] = paths.emplace(c, fs::path());
  if (fresh) {
    it->second = kRoot.fresh(std::string("recording_") + compression_name(c) + ".bag");
    test::write_recording(it->second, c);
  }
  return it->second;
}

std::string ros_time(std::int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%lld.%09lld", static_cast<long long>(ns / 1000000000),
                static_cast<long long>(ns % 1000000000));
  return b;
}

std::map<std::string, std::size_t> counts_of(const BagReader& r) {
  std::map<std::string, std::size_t> out;
  for (const TopicInfo& t : r.topics()) out[t.topic] = t.count;
  return out;
}

// The IMU samples of a cut bag are the recording's first ones: the stamps
// python3-rosbag reads from the reindexed copy, each sample its own (k).
void expect_first_imu_samples(const BagReader& r, const json& layout) {
  const auto imu = r.read<ImuData>("/imu");
  const json& stamps = layout["reindexed_imu_stamps"];
  ASSERT_EQ(imu.size(), stamps.size());
  ASSERT_GT(imu.size(), 10u);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    EXPECT_EQ(ros_time(imu[k].stamp_ns), stamps[k].get<std::string>()) << k;
    EXPECT_EQ(imu[k].angular_velocity[0], static_cast<double>(k)) << k;
  }
}

class CutRecording : public ::testing::TestWithParam<BagCompression> {};

TEST_P(CutRecording, ReadsTheWholeChunksOfItsFirst40PercentAndSaysWhatIsLost) {
  if (const std::string why = test::python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << "python3-rosbag: " << why;
  const fs::path& whole = recording(GetParam());
  json layout;
  std::string why;
  const std::uintmax_t cut = test::cut_inside_a_chunk(whole, 0.4, &layout, &why);
  ASSERT_TRUE(layout.is_object()) << why;
  const fs::path path = kRoot.fresh(std::string("cut_") + compression_name(GetParam()) + ".bag");
  test::copy_head(whole, path, cut);
  ASSERT_TRUE(layout["cut_chunk"].is_number()) << "40% is not inside a chunk: " << why;
  const std::size_t k = layout["cut_chunk"];
  ASSERT_GE(k, 2u) << "the recording has too few chunks: " << why;
  const json& c = layout["chunks"][k];

  const BagReader r(path.string());
  const BagRecovery& rec = r.recovery();
  EXPECT_TRUE(rec.recovered);
  EXPECT_EQ(rec.cause, "is cut off before its index (the file has " + std::to_string(cut) +
                           " bytes; its index was to start at byte " +
                           std::to_string(layout["index_pos"].get<std::uint64_t>()) + ")");
  EXPECT_EQ(rec.chunks, k);  // those before the cut one
  EXPECT_FALSE(rec.cut_after_chunk);
  EXPECT_EQ(rec.file_bytes, cut);
  EXPECT_EQ(rec.lost_from, c["pos"].get<std::uint64_t>());
  EXPECT_EQ(rec.lost_bytes, cut - c["pos"].get<std::uint64_t>());
  const std::string chunk_cut =
      "a chunk cut off after " + std::to_string(cut - c["data_pos"].get<std::uint64_t>()) +
      " of its " + std::to_string(c["data_size"].get<std::uint64_t>()) + " bytes";
  const std::string lost_start = "the last " + std::to_string(rec.lost_bytes) +
                                 " bytes, from byte " + std::to_string(rec.lost_from) + ": " +
                                 chunk_cut;
  if (GetParam() == BagCompression::kNone) {
    EXPECT_TRUE(rec.lost_messages_counted);
    EXPECT_EQ(rec.lost_messages, c["whole_before_cut"].get<std::uint64_t>());
    EXPECT_GT(rec.lost_messages, 0u);
    EXPECT_EQ(rec.lost(),
              lost_start + ", " + std::to_string(rec.lost_messages) + " whole messages");
  } else {
    EXPECT_FALSE(rec.lost_messages_counted);
    EXPECT_EQ(rec.lost(), lost_start + " (" + compression_name(GetParam()) +
                              "-compressed), whose messages cannot be counted");
  }

  // What `rosbag reindex` keeps of the same copy, and what rosbag's index of
  // the whole bag says its first k chunks hold.
  const auto counts = counts_of(r);
  EXPECT_EQ(counts, (layout["reindexed"].get<std::map<std::string, std::size_t>>()));
  std::map<std::string, std::size_t> first_chunks;
  for (std::size_t i = 0; i < k; ++i)
    for (const auto& [topic, n] : layout["chunks"][i]["counts"].items())
      first_chunks[topic] += n.get<std::size_t>();
  EXPECT_EQ(counts, first_chunks);
  EXPECT_EQ(rec.messages, counts.at("/imu") + counts.at("/lidar"));

  expect_first_imu_samples(r, layout);
  // The scans, point for point, as the whole bag's through its index.
  const auto scans = r.read<CloudData>("/lidar");
  const auto all = BagReader(whole.string()).read<CloudData>("/lidar");
  ASSERT_EQ(scans.size(), counts.at("/lidar"));
  ASSERT_LT(scans.size(), all.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].stamp_ns, all[i].stamp_ns) << i;
    ASSERT_EQ(scans[i].points.size(), all[i].points.size()) << i;
    EXPECT_EQ(scans[i].time_field, "t");
    for (std::size_t p : {std::size_t{0}, std::size_t{4567}, all[i].points.size() - 1}) {
      EXPECT_EQ(scans[i].points[p].x, all[i].points[p].x) << i << " " << p;
      EXPECT_EQ(scans[i].points[p].time_offset, all[i].points[p].time_offset) << i << " " << p;
    }
  }
  // for_each: every message once, in record-time order across the topics.
  std::int64_t last = 0;
  std::size_t n = 0;
  r.for_each({}, [&](const BagMessage& m) {
    EXPECT_GE(m.record_ns, last) << m.topic;
    last = m.record_ns;
    ++n;
  });
  EXPECT_EQ(n, rec.messages);
}

INSTANTIATE_TEST_SUITE_P(Compression, CutRecording,
                         ::testing::Values(BagCompression::kNone, BagCompression::kLz4,
                                           BagCompression::kBz2),
                         [](const auto& info) {
                           return std::string(compression_name(info.param));
                         });

TEST(CutBag, InsideItsIndexLosesNoMessage) {
  if (const std::string why = test::python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << "python3-rosbag: " << why;
  const fs::path& whole = recording(BagCompression::kNone);
  const std::uintmax_t size = fs::file_size(whole), cut = size - 10;
  const fs::path path = kRoot.fresh("cut_in_index.bag");
  test::copy_head(whole, path, cut);
  std::string why;
  const json layout = test::bag_layout(whole, cut, &why);
  ASSERT_TRUE(layout.is_object()) << why;
  const auto index_pos = layout["index_pos"].get<std::uint64_t>();
  const BagReader r(path.string());
  const BagRecovery& rec = r.recovery();
  EXPECT_TRUE(rec.recovered);
  EXPECT_EQ(rec.cause, "has a cut-off or damaged index (from byte " + std::to_string(index_pos) +
                           " of its " + std::to_string(cut) + " bytes)");
  EXPECT_EQ(rec.chunks, layout["chunks"].size());
  EXPECT_TRUE(rec.cut_after_chunk);
  EXPECT_EQ(rec.lost(), "the last " + std::to_string(cut - index_pos) + " bytes, from byte " +
                            std::to_string(index_pos) + ": the index, no whole message");
  // Every message, as rosbag's index of the whole bag counts them.
  std::map<std::string, std::size_t> all, but_last;
  for (std::size_t i = 0; i < layout["chunks"].size(); ++i)
    for (const auto& [topic, n] : layout["chunks"][i]["counts"].items()) {
      all[topic] += n.get<std::size_t>();
      if (i + 1 < layout["chunks"].size()) but_last[topic] += n.get<std::size_t>();
    }
  EXPECT_EQ(all, (std::map<std::string, std::size_t>{{"/imu", 800}, {"/lidar", 40}}));
  EXPECT_EQ(counts_of(r), all);
  // `rosbag reindex` of the same copy drops the last chunk: it stops at the
  // first record it cannot read whole, here the index after that chunk
  // (what docs/ros.md and bag_player's warning say).
  EXPECT_EQ(layout["reindexed"].get<decltype(but_last)>(), but_last);
}

// A robot that lost power: the writer never closed the bag, so its file
// header points to no index and its last chunk has no sizes (what reaches
// the file of it is what stdio had flushed).
TEST(CutBag, AWriterKilledMidRecordingLeavesAnUnfinishedChunk) {
  if (const std::string why = test::python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << "python3-rosbag: " << why;
  const fs::path path = kRoot.fresh("killed.bag");
  constexpr int kImu = 500, kScans = kImu / 20;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* w = new BagWriter(path.string());  // never destroyed: that would close the bag
    test::write_samples(*w, kImu);
    ::_exit(0);  // no stdio flush either: as if the power went
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::string why;
  const json layout = test::bag_layout(path, fs::file_size(path), &why);
  ASSERT_TRUE(layout.is_object()) << why;

  const BagReader r(path.string());
  const BagRecovery& rec = r.recovery();
  EXPECT_TRUE(rec.recovered);
  EXPECT_EQ(rec.cause, "has no index (its writer never closed it)");
  EXPECT_GE(rec.chunks, 2u);
  EXPECT_THAT(rec.lost(), StartsWith("the last " + std::to_string(rec.lost_bytes) +
                                     " bytes, from byte " + std::to_string(rec.lost_from) +
                                     ": an unfinished chunk (its writer never closed it), "));
  EXPECT_THAT(rec.lost(), HasSubstr(" bytes, " + std::to_string(rec.lost_messages) + " whole"));
  const auto counts = counts_of(r);
  EXPECT_EQ(counts, (layout["reindexed"].get<std::map<std::string, std::size_t>>()));
  expect_first_imu_samples(r, layout);
  // What the unfinished chunk holds whole, and at most a few IMU samples
  // (about 300 bytes each) in stdio's unflushed buffer and cut mid-record.
  const std::uint64_t written = kImu + kScans;
  EXPECT_LE(rec.messages + rec.lost_messages, written);
  EXPECT_GE(rec.messages + rec.lost_messages, written - 20);
  EXPECT_GT(rec.lost_messages, 0u);
}

// ------------------------------------------------ nothing left to read

TEST(CutBag, InsideItsFileHeaderIsALocatedError) {
  const fs::path& whole = recording(BagCompression::kNone);
  const fs::path path = kRoot.fresh("cut_in_header.bag");
  const std::string bag = "BagReader: '" + path.string() + "' ";
  test::copy_head(whole, path, 2000);
  EXPECT_EQ(error_of<std::runtime_error>([&] { BagReader r(path.string()); }),
            bag +
                "is cut off inside its file header: the file has 2000 bytes, the header record "
                "ends at byte 4117; no chunk is left to read");
  test::copy_head(whole, path, 40);  // inside the header's fields
  EXPECT_EQ(error_of<std::runtime_error>([&] { BagReader r(path.string()); }),
            bag +
                "is cut off inside its file header: the file has 40 bytes, the header record "
                "ends at byte 4117 in bags rosbag writes; no chunk is left to read");
  test::copy_head(whole, path, 8);
  EXPECT_EQ(error_of<std::runtime_error>([&] { BagReader r(path.string()); }),
            bag + "is cut off inside its version line, after 8 of its 13 bytes");
}

TEST(CutBag, InsideItsFirstChunkIsALocatedError) {
  if (const std::string why = test::python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << "python3-rosbag: " << why;
  const fs::path& whole = recording(BagCompression::kNone);
  const fs::path path = kRoot.fresh("cut_in_first_chunk.bag");
  std::string why;
  const json layout = test::bag_layout(whole, 4117 + 8000, &why);
  ASSERT_TRUE(layout.is_object()) << why;
  ASSERT_EQ(layout["cut_chunk"], 0) << why;
  const json& c = layout["chunks"][0];
  // The connection records (with the types' definitions) and the first IMU
  // sample are whole; the first scan is cut.
  ASSERT_EQ(c["whole_before_cut"], 1) << why;
  test::copy_head(whole, path, 4117 + 8000);
  EXPECT_EQ(error_of<std::runtime_error>([&] { BagReader r(path.string()); }),
            "BagReader: '" + path.string() +
                "' is cut off before its index (the file has 12117 bytes; its index was to start "
                "at byte " +
                std::to_string(layout["index_pos"].get<std::uint64_t>()) +
                ") and has no whole chunk, so no message to read; lost: the last 8000 bytes, "
                "from byte 4117: a chunk cut off after " +
                std::to_string(12117 - c["data_pos"].get<std::uint64_t>()) + " of its " +
                std::to_string(c["data_size"].get<std::uint64_t>()) + " bytes, 1 whole message");
}

}  // namespace
}  // namespace amflow::ros_bridge
