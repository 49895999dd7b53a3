// The policy_tools plugin: the demonstration recorder node, and the commands
// `amflow train` and `amflow import` (commands/). Apart from the inference
// node's plugin (policy_diffusion), so that the main job builds and loads
// neither the trainer nor the importers.
#include <optional>

#include "amflow/math/plan_sampling.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "amflow/policy/dataset.hpp"

namespace amflow::policy {

/// Records a demonstration into the HDF5 dataset at the end of the run.
class DemoRecorder final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Records one demonstration per run into an HDF5 dataset (robomimic-like layout, see "
         "docs/policy.md): at its rate, the camera image, EE pose and gripper width, and as the "
         "action the demonstrator's commanded EE pose at the same instant. Appends "
         "/data/demo_<i> when the run stops (only if the task succeeded, unless "
         "only_successful is false). Sets the metrics of `amflow collect`'s convention: "
         "collect.saved (1 kept, 0 discarded), collect.samples, and collect.failed when the "
         "file could not be written; and demo.success.")
        .default_rate(10.0)
        .input<msgs::Image>("camera", "egocentric RGB8 image")
        .input<msgs::Pose>("ee_pose", "measured world_T_ee")
        .input<msgs::Scalar>("gripper", "measured gripper width, m",
                             InputOptions{.required = false})
        .input<msgs::EePlan>("action", "the demonstrator's commanded EE plan")
        .input<msgs::TaskStatus>("task", "task state (success, hole)",
                                 InputOptions{.required = false});
    s.required_param<std::string>("file",
                                  "HDF5 dataset to append to (relative: to the working folder)");
    s.param("only_successful", true, "discard demonstrations that did not succeed");
    s.param("tail", 1.0, "seconds recorded after the success first holds")
        .unit("s")
        .range(0.0, 60.0);
    s.param("env", "amflow handheld UMI, world indoor", "env attribute of a new file");
  }

  void configure() override {
    camera_ = input<msgs::Image>("camera");
    ee_ = input<msgs::Pose>("ee_pose");
    gripper_ = input<msgs::Scalar>("gripper");
    action_ = input<msgs::EePlan>("action");
    task_ = input<msgs::TaskStatus>("task");
    file_ = param<std::string>("file");
    if (file_.empty()) throw ConfigError("file", "file must name an HDF5 dataset");
    only_ok_ = param<bool>("only_successful");
    tail_ = Time::from_seconds(param<double>("tail"));
    info_.env = param<std::string>("env");
    if (context().rate() <= 0) throw ConfigError("", "demo_recorder needs a rate (the dataset's)");
    info_.obs_rate_hz = info_.action_rate_hz = context().rate();
    demo_.seed = context().seed();
  }

  void step(Time now) override {
    const auto task = task_.latest();
    if (task) {
      for (int i = 0; i < 3; ++i) demo_.hole_center[i] = task->target_position(i);
      if (task->success && !success_at_) success_at_ = now;
    }
    if (success_at_ && now > *success_at_ + tail_) return;
    const auto img = camera_.latest();
    const auto ee = ee_.latest();
    const auto plan = action_.latest();
    if (!img || !ee || !plan) return;
    // The image must be of this instant (a camera at the recorder's rate).
    const double half = 0.5 / context().rate();
    if (std::abs((img->stamp - now).seconds()) > half) {
      ++stale_;
      return;
    }
    if (demo_.size() == 0) {
      demo_.width = img->width;
      demo_.height = img->height;
    } else if (img->width != demo_.width || img->height != demo_.height) {
      throw std::runtime_error("the camera image size changed during the demonstration");
    }
    const math::EeTarget a = math::sample_plan(*plan, now);
    if (!a.valid) return;
    demo_.rgb.insert(demo_.rgb.end(), img->data.begin(), img->data.end());
    const Eigen::Matrix3d R = ee->orientation.normalized().toRotationMatrix();
    const auto r6 = math::rotation_to_rot6d(R);
    for (int i = 0; i < 3; ++i) demo_.eef_pos.push_back(static_cast<float>(ee->position(i)));
    for (int i = 0; i < 6; ++i) demo_.eef_rot6d.push_back(static_cast<float>(r6(i)));
    const auto g = gripper_.connected() ? gripper_.latest() : nullptr;
    demo_.gripper_width.push_back(static_cast<float>(g ? g->value : a.gripper_width));
    demo_.timestamp.push_back(now.seconds());
    const auto ra6 = math::rotation_to_rot6d(a.orientation.toRotationMatrix());
    for (int i = 0; i < 3; ++i) demo_.actions.push_back(static_cast<float>(a.position(i)));
    for (int i = 0; i < 6; ++i) demo_.actions.push_back(static_cast<float>(ra6(i)));
    demo_.actions.push_back(static_cast<float>(a.gripper_width));
  }

  void stop() override {
    demo_.success = success_at_.has_value();
    const bool keep = demo_.size() > 0 && (demo_.success || !only_ok_);
    set_metric("collect.samples", static_cast<double>(demo_.size()));
    set_metric("demo.success", demo_.success ? 1.0 : 0.0);
    if (stale_) log().warn(stale_, " steps without an image of that instant were skipped");
    if (!keep) {
      set_metric("collect.saved", 0.0);
      return;
    }
    try {
      const std::string g = append_demo(file_, demo_, info_);
      log().info("wrote ", demo_.size(), " samples to ", file_, " /data/", g);
      set_metric("collect.saved", 1.0);
    } catch (const std::exception& e) {
      log().error("could not write the demonstration: ", e.what());
      set_metric("collect.saved", 0.0);
      set_metric("collect.failed", 1.0);
    }
  }

 private:
  Input<msgs::Image> camera_;
  Input<msgs::Pose> ee_;
  Input<msgs::Scalar> gripper_;
  Input<msgs::EePlan> action_;
  Input<msgs::TaskStatus> task_;
  std::string file_;
  bool only_ok_ = true;
  Time tail_;
  DatasetInfo info_;
  Demo demo_;
  std::optional<Time> success_at_;
  std::uint64_t stale_ = 0;
};

}  // namespace amflow::policy

AMFLOW_PLUGIN(policy_tools, "0.1.0",
              amflow::node_type<amflow::policy::DemoRecorder>("demo_recorder"));
