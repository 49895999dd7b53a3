// FrameSource on files that ffmpeg wrote: the frames' count, timestamps and
// colours after the crop and resize (RGB order), the centre crop's geometry,
// rewinding, and each bad input's located error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "amflow/camera/frame_source.hpp"
#include "camera_test_media.hpp"

using namespace amflow::camera;
namespace fs = std::filesystem;

namespace {

struct Rgb {
  int r, g, b;
};
Rgb pixel(const Frame& f, int w, int x, int y) {
  const std::size_t i =
      (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 3;
  return {f.rgb[i], f.rgb[i + 1], f.rgb[i + 2]};
}
void expect_near(Rgb got, Rgb want, int tol, const std::string& what) {
  EXPECT_NEAR(got.r, want.r, tol) << what;
  EXPECT_NEAR(got.g, want.g, tol) << what;
  EXPECT_NEAR(got.b, want.b, tol) << what;
}

SourceOptions file_options(const std::string& path) {
  SourceOptions o;
  o.source = path;
  return o;
}

/// The SourceError of opening `o`: "option: message".
std::string error_of(const SourceOptions& o) {
  try {
    FrameSource s(o);
  } catch (const SourceError& e) {
    return e.option() + ": " + e.what();
  }
  return "no error";
}

}  // namespace

TEST(FrameSource, DecodesEveryFrameOfAnH264FileWithItsTimestampsAndColoursInRgbOrder) {
  FrameSource s(file_options(test_media::colors_mp4()));
  EXPECT_TRUE(s.is_file());
  EXPECT_EQ(s.native_width(), 320);
  EXPECT_EQ(s.native_height(), 240);
  EXPECT_DOUBLE_EQ(s.fps(), 10.0);
  Frame f;
  int n = 0;
  while (s.read(f)) {
    ASSERT_EQ(f.rgb.size(), 96u * 96u * 3u);
    EXPECT_EQ(f.index, n);
    EXPECT_NEAR(f.pts, 0.1 * n, 1e-6) << "frame " << n;
    const Rgb want = n < 10 ? Rgb{255, 0, 0} : n < 20 ? Rgb{0, 255, 0} : Rgb{0, 0, 255};
    // H.264 at its default quality on flat colours: a few levels off.
    for (const auto& [x, y] : {std::pair{0, 0}, {48, 48}, {95, 95}})
      expect_near(pixel(f, 96, x, y), want, 12, "frame " + std::to_string(n));
    ++n;
  }
  EXPECT_EQ(n, 30);
  EXPECT_FALSE(s.read(f));  // stays at the end
}

TEST(FrameSource, CentreCropKeepsTheMiddleAndNoCropResizesTheWholeFrame) {
  SourceOptions o = file_options(test_media::bands_avi());
  Frame f;
  {
    FrameSource s(o);  // 352x240 -> centre 240x240 (x from 56) -> 96x96: only green
    ASSERT_TRUE(s.read(f));
    for (const int x : {0, 1, 48, 94, 95})
      expect_near(pixel(f, 96, x, 50), {0, 255, 0}, 10, "centre crop, x = " + std::to_string(x));
  }
  o.crop = Crop::none;
  o.width = 176;
  o.height = 60;  // 352x240 -> 176x60: every 2 source columns make one
  FrameSource s(o);
  ASSERT_TRUE(s.read(f));
  ASSERT_EQ(f.rgb.size(), 176u * 60u * 3u);
  expect_near(pixel(f, 176, 5, 30), {255, 0, 0}, 10, "no crop, red band");
  expect_near(pixel(f, 176, 88, 30), {0, 255, 0}, 10, "no crop, middle");
  expect_near(pixel(f, 176, 170, 30), {0, 0, 255}, 10, "no crop, blue band");
}

TEST(FrameSource, CentreCropRectangles) {
  auto eq = [](CropRect r, CropRect w) {
    return r.x == w.x && r.y == w.y && r.width == w.width && r.height == w.height;
  };
  EXPECT_TRUE(eq(center_crop(640, 480, 96, 96), {80, 0, 480, 480}));
  EXPECT_TRUE(eq(center_crop(480, 640, 96, 96), {0, 80, 480, 480}));
  EXPECT_TRUE(eq(center_crop(640, 480, 160, 90), {0, 60, 640, 360}));
  EXPECT_TRUE(eq(center_crop(640, 480, 320, 240), {0, 0, 640, 480}));  // same aspect
}

TEST(FrameSource, RewindStartsAgainAtTheFirstFrame) {
  FrameSource s(file_options(test_media::colors_mp4()));
  Frame f;
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(s.read(f));
  expect_near(pixel(f, 96, 48, 48), {0, 0, 255}, 12, "frame 24");
  ASSERT_TRUE(s.rewind());
  ASSERT_TRUE(s.read(f));
  EXPECT_EQ(f.index, 0);
  EXPECT_NEAR(f.pts, 0.0, 1e-9);
  expect_near(pixel(f, 96, 48, 48), {255, 0, 0}, 12, "frame 0 after the rewind");
}

TEST(FrameSource, MissingFileIsASourceError) {
  const std::string e = error_of(file_options("/nonexistent/clip.mp4"));
  EXPECT_EQ(e, "source: video file '/nonexistent/clip.mp4' does not exist");
}

TEST(FrameSource, FileOpenCvCannotDecodeIsASourceError) {
  const auto p = test_media::dir() / "garbage.mp4";
  {
    std::ofstream out(p, std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>((i * 7919) & 0xff));
  }
  const std::string e = error_of(file_options(p.string()));
  EXPECT_EQ(e.rfind("source: ", 0), 0u) << e;
  EXPECT_NE(e.find("garbage.mp4"), std::string::npos) << e;
  EXPECT_TRUE(e.find("cannot open") != std::string::npos ||
              e.find("cannot decode") != std::string::npos)
      << e;
}

TEST(FrameSource, TruncatedFileIsASourceError) {
  const auto full = test_media::colors_mp4();
  const auto p = test_media::dir() / "truncated.mp4";
  {
    std::ifstream in(full, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(p, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string e = error_of(file_options(p.string()));
  EXPECT_EQ(e.rfind("source: ", 0), 0u) << e;
  EXPECT_NE(e.find("truncated.mp4"), std::string::npos) << e;
}

TEST(FrameSource, MissingDeviceIsASourceErrorListingTheDevices) {
  SourceOptions o;
  o.source = "/dev/video_amflow_absent";
  const std::string e = error_of(o);
  EXPECT_EQ(e.rfind("source: camera device '/dev/video_amflow_absent' does not exist (", 0), 0u)
      << e;
  EXPECT_NE(e.find("/dev/video"), std::string::npos) << e;
  o.source = "57";
  EXPECT_EQ(error_of(o).rfind("source: camera index 57: /dev/video57 does not exist (", 0), 0u)
      << error_of(o);
}

TEST(FrameSource, ThisMachinesAbsentVideo0IsAClearError) {
  if (fs::exists("/dev/video0")) GTEST_SKIP() << "this machine has a /dev/video0";
  SourceOptions o;
  o.source = "/dev/video0";
  EXPECT_EQ(error_of(o),
            "source: camera device '/dev/video0' does not exist (this machine has no /dev/video* "
            "device)");
}

TEST(FrameSource, CaptureSettingsForAFileAndABadFourccAreErrorsOfThoseOptions) {
  SourceOptions o = file_options(test_media::colors_mp4());
  o.capture_width = 640;
  EXPECT_EQ(error_of(o).rfind("capture_width: capture_width applies to cameras only", 0), 0u)
      << error_of(o);
  o.capture_width = 0;
  o.fourcc = "MJPG";
  EXPECT_EQ(error_of(o).rfind("fourcc: fourcc applies to cameras only", 0), 0u) << error_of(o);
  o.fourcc = "MJP";
  EXPECT_EQ(error_of(o), "fourcc: fourcc 'MJP' is not four characters (e.g. MJPG, YUYV)");
}
