// Every pipeline shipped in pipelines/ (and every one of its variants)
// loads, resolves against the built plugins, and configures: what users run
// first must never rot.
#include <fstream>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {
// A pipeline of an optional plugin this build lacks (pcl_io needs PCL).
bool needs_missing_plugin([[maybe_unused]] const fs::path& file) {
#ifdef AMFLOW_TEST_HAVE_PCL_IO
  return false;
#else
  std::ifstream f(file);
  for (std::string line; std::getline(f, line);)
    if (line.rfind("plugins:", 0) == 0 && line.find("pcl_io") != std::string::npos) return true;
  return false;
#endif
}

std::vector<std::string> shipped() {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(std::string(AMFLOW_SOURCE_DIR) + "/pipelines"))
    // pipelines/ros/ need a ROS master (ros_source, ros_sink) or a bag the user
    // names (lio_replay: --set ...params.bag=RUN/run.bag) to configure;
    // ros_bridge's tests run them (ros_bridge.LiveNodes*, ros_bridge.BagPlayer*).
    if (e.path().extension() == ".yaml" && e.path().parent_path().filename() != "common" &&
        e.path().parent_path().filename() != "ros" && !needs_missing_plugin(e.path()))
      out.push_back(fs::relative(e.path(), std::string(AMFLOW_SOURCE_DIR) + "/pipelines").string());
  std::sort(out.begin(), out.end());
  return out;
}
class ShippedPipeline : public ::testing::TestWithParam<std::string> {};
}  // namespace

TEST_P(ShippedPipeline, ChecksWithEveryVariant) {
  const fs::path file = fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / GetParam();
  std::unique_ptr<test::Loaded> l;
  ASSERT_NO_THROW(l = test::load_file(file)) << test::config_error_of([&] { test::load_file(file); });
  ASSERT_NO_THROW(Engine(l->graph, {}));
  for (const auto& v : l->cfg.variants) {
    LoadOptions o;
    o.variant = v.name;
    std::unique_ptr<test::Loaded> lv;
    ASSERT_NO_THROW(lv = test::load_file(file, o)) << v.name << ": " << test::config_error_of([&] {
      test::load_file(file, o);
    });
    EXPECT_NO_THROW(Engine(lv->graph, {})) << v.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Pipelines, ShippedPipeline, ::testing::ValuesIn(shipped()),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.size() - 5);
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });
