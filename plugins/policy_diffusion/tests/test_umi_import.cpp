// UMI's zarr replay buffers in: stores written by python3-zarr and libjxl's
// cjxl (tests/umi_store.py), not by amflow, read back value for value.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <tuple>

#include "amflow/math/rotation.hpp"
#include "amflow/policy/umi_import.hpp"

using namespace amflow::policy;
namespace math = amflow::math;
namespace fs = std::filesystem;

namespace {

fs::path dir() {
  const auto d = fs::temp_directory_path() / "amflow-tests" / "umi_import";
  fs::create_directories(d);
  return d;
}

// Writes a store (and its zip) with the independent tools; returns the expected values.
nlohmann::json make_store(const std::string& name, bool lossy = false) {
  const fs::path store = dir() / (name + ".zarr");
  fs::remove_all(store);
  fs::remove(dir() / (name + ".zarr.zip"));
  const std::string cmd = "/usr/bin/python3 " + std::string(AMFLOW_SOURCE_DIR) +
                          "/plugins/policy_diffusion/tests/umi_store.py " + store.string() + " " +
                          (dir() / (name + ".json")).string() + " --zip " +
                          (dir() / (name + ".zarr.zip")).string() + (lossy ? " --lossy" : "") +
                          " > /dev/null";
  if (std::system(cmd.c_str()) != 0) return nullptr;
  std::ifstream f(dir() / (name + ".json"));
  return nlohmann::json::parse(f);
}

bool tools_present() {
  return std::system("/usr/bin/python3 -c 'import zarr, numcodecs' 2>/dev/null") == 0 &&
         std::system("command -v cjxl > /dev/null && command -v djxl > /dev/null") == 0;
}

std::vector<Demo> read_all(const std::string& store, const UmiImportOptions& o,
                           DatasetInfo* info = nullptr) {
  std::vector<Demo> demos;
  const DatasetInfo i = read_umi_store(store, o, [&](Demo&& d) { demos.push_back(std::move(d)); });
  if (info) *info = i;
  return demos;
}

std::string error_of(const std::string& store, const UmiImportOptions& o = {}) {
  try {
    read_all(store, o);
  } catch (const std::runtime_error& e) {  // the documented error, nothing else
    return e.what();
  }
  return "(no error)";
}

void rewrite(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << bytes;
}

}  // namespace

// Every sample of both episodes, at the store's own size and every sample
// kept: poses within 1e-6, gripper widths exactly, images exactly (cjxl -d 0
// is lossless), the rotation vector in amflow's rot6d, the action the pose
// there; the directory and the zip give the same.
TEST(UmiImport, AStoreFromZarrAndCjxlReadsWithItsValues) {
  ASSERT_TRUE(tools_present()) << "python3-zarr and libjxl-tools: run scripts/install_deps.sh";
  const auto want = make_store("lossless");
  ASSERT_FALSE(want.is_null());
  const int H = want["height"], W = want["width"];
  UmiImportOptions o;
  o.every = 1;
  o.height = H;
  o.width = W;
  for (const char* suffix : {".zarr", ".zarr.zip"}) {
    SCOPED_TRACE(suffix);
    DatasetInfo info;
    const auto demos = read_all((dir() / (std::string("lossless") + suffix)).string(), o, &info);
    EXPECT_DOUBLE_EQ(info.obs_rate_hz, 60.0);
    const auto ends = want["episode_ends"].get<std::vector<int>>();
    ASSERT_EQ(demos.size(), ends.size());
    int i = 0;
    for (std::size_t e = 0; e < demos.size(); ++e) {
      const Demo& d = demos[e];
      ASSERT_EQ(static_cast<int>(d.size()), ends[e] - (e ? ends[e - 1] : 0));
      EXPECT_NO_THROW(d.check());
      EXPECT_EQ(d.seed, e);
      for (std::size_t t = 0; t < d.size(); ++t, ++i) {
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(d.eef_pos[3 * t + k], want["eef_pos"][i][k].get<double>(), 1e-6);
          EXPECT_NEAR(d.actions[10 * t + k], want["eef_pos"][i][k].get<double>(), 1e-6);
        }
        const Eigen::Vector3d w(want["eef_rot_axis_angle"][i][0].get<double>(),
                                want["eef_rot_axis_angle"][i][1].get<double>(),
                                want["eef_rot_axis_angle"][i][2].get<double>());
        const auto r6 = math::rotation_to_rot6d(math::so3_exp(w));
        for (int k = 0; k < 6; ++k) {
          EXPECT_NEAR(d.eef_rot6d[6 * t + k], r6(k), 1e-6);
          EXPECT_NEAR(d.actions[10 * t + 3 + k], r6(k), 1e-6);
        }
        EXPECT_FLOAT_EQ(d.gripper_width[t], want["gripper_width"][i].get<float>());
        EXPECT_FLOAT_EQ(d.actions[10 * t + 9], want["gripper_width"][i].get<float>());
        EXPECT_DOUBLE_EQ(d.timestamp[t], static_cast<double>(t) / 60.0);
        const auto px = want["frames"][i].get<std::vector<int>>();
        ASSERT_EQ(px.size(), static_cast<std::size_t>(H * W * 3));
        for (std::size_t k = 0; k < px.size(); ++k)
          ASSERT_EQ(d.rgb[t * px.size() + k], px[k]) << "sample " << i << " byte " << k;
      }
    }
  }
}

// A lossy store: images within the codec's loss of what djxl decodes
// (libjxl's own decoder, the reference), here exactly equal; and the
// default import (every 6th sample, 96x96) keeps the right samples.
TEST(UmiImport, ALossyStoreAndTheDefaultRateAndSize) {
  ASSERT_TRUE(tools_present());
  const auto want = make_store("lossy", true);
  ASSERT_FALSE(want.is_null());
  const int H = want["height"], W = want["width"];
  UmiImportOptions o;
  o.every = 1;
  o.height = H;
  o.width = W;
  const auto demos = read_all((dir() / "lossy.zarr").string(), o);
  int i = 0, max_diff = 0;
  for (const Demo& d : demos)
    for (std::size_t t = 0; t < d.size(); ++t, ++i) {
      const auto px = want["frames"][i].get<std::vector<int>>();
      for (std::size_t k = 0; k < px.size(); ++k)
        max_diff = std::max(max_diff, std::abs(d.rgb[t * px.size() + k] - px[k]));
    }
  EXPECT_LE(max_diff, 1) << "libjxl and djxl decode the same bytes";
  const auto tenth = read_all((dir() / "lossy.zarr").string(), UmiImportOptions{});
  ASSERT_EQ(tenth.size(), 2u);
  EXPECT_EQ(tenth[0].size(), 2u);  // samples 0 and 6 of 7
  EXPECT_EQ(tenth[1].size(), 1u);  // sample 7 of 7..11
  EXPECT_EQ(tenth[0].height, 96);
  EXPECT_NEAR(tenth[0].eef_pos[3], want["eef_pos"][6][0].get<double>(), 1e-6);
  EXPECT_DOUBLE_EQ(tenth[0].timestamp[1], 0.1);
}

// The area resize against hand-computed means: a 4x4 -> 2x2 halving is the
// mean of each 2x2 block; 3 -> 2 weights the middle pixel half to each side.
TEST(UmiImport, AreaResizeAveragesTheCoveredPixels) {
  std::vector<std::uint8_t> img(4 * 4 * 3);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c)
        img[(y * 4 + x) * 3 + c] = static_cast<std::uint8_t>(10 * (y * 4 + x) + c);
  const auto half = resize_area(img.data(), 4, 4, 2, 2);
  EXPECT_EQ(half[0], (0 + 10 + 40 + 50) / 4);  // pixels (0,0) (0,1) (1,0) (1,1), channel 0
  EXPECT_EQ(half[(1 * 2 + 1) * 3 + 2], (100 + 110 + 140 + 150) / 4 + 2);
  std::vector<std::uint8_t> row = {0, 0, 0, 90, 90, 90, 180, 180, 180};  // 1x3
  const auto two = resize_area(row.data(), 1, 3, 1, 2);
  // out 0 covers [0, 1.5): pixel 0 (weight 1) and half of pixel 1: (0 + 0.5*90) / 1.5 = 30
  EXPECT_EQ(two[0], 30);
  EXPECT_EQ(two[3], 150);  // (0.5*90 + 180) / 1.5
}

// Bad input: each a located error naming the store and the array, chunk or
// episode, and `import_umi` leaves no output behind.
TEST(UmiImport, BadStoresAreLocatedErrors) {
  ASSERT_TRUE(tools_present());
  ASSERT_FALSE(make_store("bad").is_null());
  const fs::path s = dir() / "bad.zarr";
  UmiImportOptions o;
  // a corrupt image chunk
  const fs::path chunk = s / "data/camera0_rgb/3.0.0.0";
  const std::string good_chunk = [&] {
    std::ifstream f(chunk, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }();
  rewrite(chunk, good_chunk.substr(0, good_chunk.size() / 2));
  o.every = 1;
  EXPECT_TRUE(std::regex_search(
      error_of(s.string(), o),
      std::regex("bad.zarr', data/camera0_rgb/3.0.0.0: the JPEG-XL "
                 "image is truncated|bad.zarr', data/camera0_rgb/3.0.0.0: not a valid")))
      << error_of(s.string(), o);
  const fs::path out = dir() / "bad_out.h5";
  fs::remove(out);
  EXPECT_THROW(import_umi(s.string(), out.string(), o), std::runtime_error);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".importing"));
  rewrite(chunk, good_chunk);
  // a corrupt Blosc chunk
  const fs::path pos_chunk = s / "data/robot0_eef_pos/1.0";
  rewrite(pos_chunk, "garbage that is no blosc frame");
  EXPECT_TRUE(std::regex_search(error_of(s.string()),
                                std::regex("data/robot0_eef_pos/1.0: not a Blosc chunk")))
      << error_of(s.string());
  // a missing array
  fs::remove_all(s / "data/robot0_gripper_width");
  EXPECT_TRUE(std::regex_search(error_of(s.string()),
                                std::regex("bad.zarr', data/robot0_gripper_width: missing array")))
      << error_of(s.string());
  // mismatched lengths
  ASSERT_FALSE(make_store("bad2").is_null());
  const fs::path s2 = dir() / "bad2.zarr";
  {
    std::ifstream f(s2 / "data/robot0_eef_rot_axis_angle/.zarray");
    auto j = nlohmann::json::parse(f);
    j["shape"][0] = 11;
    std::ofstream(s2 / "data/robot0_eef_rot_axis_angle/.zarray") << j.dump();
  }
  EXPECT_TRUE(std::regex_search(
      error_of(s2.string()),
      std::regex("robot0_eef_rot_axis_angle: 11 samples, but data/robot0_eef_pos has 12")))
      << error_of(s2.string());
  // episode ends past the arrays
  ASSERT_FALSE(make_store("bad3").is_null());
  const fs::path s3 = dir() / "bad3.zarr";
  {
    std::ifstream f(s3 / "meta/episode_ends/.zarray");
    auto j = nlohmann::json::parse(f);
    j["dtype"] = "<f2";
    std::ofstream(s3 / "meta/episode_ends/.zarray") << j.dump();
  }
  EXPECT_TRUE(std::regex_search(
      error_of(s3.string()), std::regex("meta/episode_ends/.zarray: dtype '<f2' is not supported")))
      << error_of(s3.string());
  // metadata members of another JSON type (fuzz/regressions/fuzz_umi: a
  // compressor 0.0 escaped as json's own type_error)
  for (const auto& [key, value, message] :
       std::vector<std::tuple<const char*, nlohmann::json, const char*>>{
           {"compressor", 0.0, "compressor is neither null nor an object"},
           {"dtype", 4, "dtype is not a string"},
           {"order", nlohmann::json::array(), "order is not a string"},
           {"zarr_format", "2", "zarr_format is not 2"}}) {
    ASSERT_FALSE(make_store("bad4").is_null());
    const fs::path s4 = dir() / "bad4.zarr";
    {
      std::ifstream f(s4 / "data/robot0_eef_pos/.zarray");
      auto j = nlohmann::json::parse(f);
      j[key] = value;
      std::ofstream(s4 / "data/robot0_eef_pos/.zarray") << j.dump();
    }
    EXPECT_TRUE(std::regex_search(
        error_of(s4.string()), std::regex(std::string("data/robot0_eef_pos/.zarray: ") + message)))
        << key << ": " << error_of(s4.string());
  }
  EXPECT_TRUE(std::regex_search(error_of((dir() / "nothing.zarr").string()),
                                std::regex("UMI store '.*nothing.zarr' does not exist")));
}

// The import writes amflow's dataset: read back, the same demos.
TEST(UmiImport, ImportWritesADatasetThatReadsBack) {
  ASSERT_TRUE(tools_present());
  ASSERT_FALSE(make_store("toh5").is_null());
  const fs::path out = dir() / "toh5.h5";
  fs::remove(out);
  UmiImportOptions o;
  o.every = 2;
  o.height = o.width = 16;
  std::vector<Demo> direct = read_all((dir() / "toh5.zarr.zip").string(), o);
  EXPECT_EQ(import_umi((dir() / "toh5.zarr.zip").string(), out.string(), o), 2u);
  DatasetInfo info;
  const auto back = read_demos(out.string(), &info);
  EXPECT_DOUBLE_EQ(info.obs_rate_hz, 30.0);
  ASSERT_EQ(back.size(), direct.size());
  for (std::size_t e = 0; e < back.size(); ++e) {
    EXPECT_EQ(back[e].rgb, direct[e].rgb);
    for (std::size_t k = 0; k < back[e].eef_pos.size(); ++k)
      EXPECT_NEAR(back[e].eef_pos[k], direct[e].eef_pos[k], 1e-7);
  }
  EXPECT_THROW(import_umi((dir() / "toh5.zarr.zip").string(), out.string(), o), std::runtime_error);
}
