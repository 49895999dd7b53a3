// The pcl_io plugin: `pcd_writer`, which saves the latest point cloud it
// received (the LIO's map, say) as a PCD file at the end of the run, and
// every save_period on the way so that a crashed run keeps the last one.
#include <filesystem>
#include <stdexcept>

#include "amflow/cloud/cloud_io.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"

namespace amflow::cloud {

class PcdWriter final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Saves the latest point cloud received on `cloud` (e.g. lio_estimator's `map`) as a "
         "binary PCD file, float32 x y z (and intensity with `intensity: true`), when the run "
         "stops, and every save_period of node time before that, each time atomically (a "
         "temporary file renamed over the last), so a crashed run keeps its last save. A "
         "`file` ending in .ply writes binary PLY instead. Opens with pcl_viewer, CloudCompare "
         "or PCL's reader (docs/estimation.md). Metrics: <name>.points (of the last save), "
         "<name>.saves, <name>.failed (1 when a save failed; the run goes on).")
        .default_rate(1.0)
        .input<msgs::PointCloud>("cloud",
                                 "the cloud to save, in the frame it should have in the file",
                                 InputOptions{.feedthrough = false});
    s.required_param<std::string>(
        "file", "the .pcd (or .ply) file written; relative: to the working folder of the run");
    s.param("save_period", 10.0,
            "also saves this often while running (node time); 0: only when the run stops")
        .unit("s")
        .range(0.0, 1e6);
    s.param("intensity", false, "also write the points' intensity field");
    s.param("ascii", false, "write ASCII instead of binary (larger, slower; for reading by eye)");
  }

  void configure() override {
    cloud_ = input<msgs::PointCloud>("cloud");
    file_ = param<std::string>("file");
    const std::string ext = std::filesystem::path(file_).extension().string();
    if (ext != ".pcd" && ext != ".ply")
      throw ConfigError("file", "file must end in .pcd or .ply, got '" + file_ + "'");
    save_period_ = Time::from_seconds(param<double>("save_period"));
    intensity_ = param<bool>("intensity");
    binary_ = !param<bool>("ascii");
  }

  void step(Time now) override {
    if (save_period_ <= Time{}) return;
    if (!have_save_time_) {
      last_save_ = now;
      have_save_time_ = true;
    }
    if (now - last_save_ < save_period_) return;
    last_save_ = now;
    save();
  }

  void stop() override {
    save();
    const std::string p = name() + ".";
    set_metric(p + "points", static_cast<double>(points_));
    set_metric(p + "saves", static_cast<double>(saves_));
    if (failed_) set_metric(p + "failed", 1.0);
    if (saves_ == 0 && !failed_) log().warn("no point cloud received: ", file_, " not written");
  }

 private:
  // Writes the latest cloud if it is not the one written last.
  void save() {
    const auto c = cloud_.latest();
    if (!c || c == saved_) return;
    Cloud out;
    out.points.reserve(c->points.size());
    if (intensity_) out.intensity.reserve(c->points.size());
    for (const auto& q : c->points) {
      out.points.emplace_back(q.x, q.y, q.z);
      if (intensity_) out.intensity.push_back(q.intensity);
    }
    try {
      const auto parent = std::filesystem::path(file_).parent_path();
      if (!parent.empty()) std::filesystem::create_directories(parent);
      write_cloud(file_, out, binary_);
      saved_ = c;
      points_ = out.points.size();
      ++saves_;
      log().info("wrote ", points_, " points (t = ", c->stamp.seconds(), " s) to ", file_);
    } catch (const std::exception& e) {
      if (!failed_) log().error("could not save the cloud: ", e.what());
      failed_ = true;
    }
  }

  Input<msgs::PointCloud> cloud_;
  std::string file_;
  Time save_period_, last_save_;
  bool have_save_time_ = false, intensity_ = false, binary_ = true, failed_ = false;
  std::shared_ptr<const msgs::PointCloud> saved_;
  std::size_t points_ = 0, saves_ = 0;
};

}  // namespace amflow::cloud

AMFLOW_PLUGIN(pcl_io, "0.1.0", amflow::node_type<amflow::cloud::PcdWriter>("pcd_writer"));
