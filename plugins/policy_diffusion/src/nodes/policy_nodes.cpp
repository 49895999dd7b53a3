// The policy_diffusion plugin: the Diffusion Policy inference node (it does
// not include libtorch: see policy_model.hpp). Recording, importing and
// training demonstrations are the policy_tools plugin's (demo_recorder.cpp,
// commands/): a robot running the policy needs none of them.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

#include "amflow/math/plan_sampling.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "amflow/policy/policy_model.hpp"
#include "amflow/policy/representation.hpp"

namespace amflow::policy {

/// Diffusion Policy inference: observations in, an EE action chunk out.
class DiffusionPolicyNode final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Visuomotor Diffusion Policy (ConditionalUnet1D + CNN image encoder, UMI relative "
         "representation): from the last obs_horizon camera images, EE poses and gripper widths, "
         "samples an action chunk with DDIM and publishes its first action_steps actions as an "
         "EePlan stamped with the observation time (waypoint k at t_obs + k * action_dt), so a "
         "consumer skips what the inference latency made stale. Give it `latency:` in the "
         "pipeline to run it asynchronously (the controller never waits for it).")
        .default_rate(10.0)
        .input<msgs::Image>("camera", "egocentric RGB8 image")
        .input<msgs::Pose>("ee_pose", "measured world_T_ee")
        .input<msgs::Scalar>("gripper", "measured gripper width, m",
                             InputOptions{.required = false})
        .output<msgs::EePlan>("ee_plan", "EE action chunk (world frame)");
    s.required_param<std::string>("checkpoint", "policy checkpoint (policy.pt from amflow train)");
    s.param("ddim_steps", 8, "DDIM denoising steps per inference").range(1, 1000);
    s.param("action_steps", 0, "actions published per chunk (0: the checkpoint's)").range(0, 1024);
    s.param("image_width", 96, "width of the camera images this node receives")
        .unit("px")
        .range(8, 4096);
    s.param("image_height", 96, "height of the camera images this node receives")
        .unit("px")
        .range(8, 4096);
    s.param("replan_every", 6,
            "run an inference every N activations (the observation history is still "
            "updated at every one): the chunk is executed for about N / rate seconds, as "
            "Diffusion Policy executes its action horizon, instead of being replaced by a "
            "fresh sample every step")
        .range(1, 1024);
    s.param("blend_time", 0.0,
            "cross-fade from the previous chunk to a new one over this time from the new "
            "chunk's start (linear in position and gripper, slerp in orientation), so that a "
            "re-anchored chunk does not step the reference of a controller that lags; 0: replace")
        .unit("s")
        .range(0.0, 10.0);
    s.param("threads", 1, "libtorch intra-op threads (process-wide)").range(1, 64);
    s.param("backend", "native",
            "the denoising U-Net's implementation: native (amflow's kernels) or "
            "torch (libtorch's modules, the reference; about 3x slower)")
        .choices({"native", "torch"});
    s.param("gripper_width", 0.02, "gripper width assumed when `gripper` is not connected")
        .unit("m")
        .range(0.0, 0.2);
  }

  void configure() override {
    camera_ = input<msgs::Image>("camera");
    ee_ = input<msgs::Pose>("ee_pose");
    gripper_ = input<msgs::Scalar>("gripper");
    out_ = output<msgs::EePlan>("ee_plan");
    DiffusionPolicyModel::set_num_threads(param<int>("threads"));
    const std::string path = context().resolve_path("checkpoint");
    try {
      model_ = DiffusionPolicyModel::load(path);
    } catch (const std::exception& e) {
      throw ConfigError("checkpoint", e.what());
    }
    model_->set_backend(param<std::string>("backend") == "torch"
                            ? DiffusionPolicyModel::Backend::torch
                            : DiffusionPolicyModel::Backend::native);
    const PolicyConfig& c = model_->config();
    const std::string where = "checkpoint '" + path + "'";
    if (c.action_dim != kPoseRowDim || c.lowdim_dim != kPoseRowDim)
      throw ConfigError("checkpoint",
                        where + " has action_dim " + std::to_string(c.action_dim) +
                            " and lowdim_dim " + std::to_string(c.lowdim_dim) +
                            "; diffusion_policy needs 10 and 10 (relative position 3, "
                            "rot6d 6, gripper width 1)");
    const int w = param<int>("image_width"), h = param<int>("image_height");
    if (w != c.image_width || h != c.image_height)
      throw ConfigError("image_width", where + " was trained on " + std::to_string(c.image_width) +
                                           "x" + std::to_string(c.image_height) +
                                           " images but this node receives " + std::to_string(w) +
                                           "x" + std::to_string(h) +
                                           " (image_width x image_height): set the camera to the "
                                           "checkpoint's size");
    steps_ = param<int>("ddim_steps");
    if (steps_ > c.num_train_timesteps)
      throw ConfigError("ddim_steps", "ddim_steps = " + std::to_string(steps_) + " exceeds the " +
                                          std::to_string(c.num_train_timesteps) +
                                          " training timesteps of " + where);
    replan_every_ = param<int>("replan_every");
    n_out_ = param<int>("action_steps");
    if (n_out_ == 0) n_out_ = c.action_steps;
    if (n_out_ > c.horizon)
      throw ConfigError("action_steps", "action_steps = " + std::to_string(n_out_) +
                                            " exceeds the horizon " + std::to_string(c.horizon) +
                                            " of " + where);
    const double rate = context().rate();
    if (rate > 0 && std::abs(rate * c.action_dt - 1.0) > 1e-6)
      throw ConfigError("", "the node's rate (" + std::to_string(rate) + " Hz) must be the " +
                                "observation rate " + std::to_string(1.0 / c.action_dt) +
                                " Hz that " + where + " was trained at");
    width_ = param<double>("gripper_width");
    blend_ = Time::from_seconds(param<double>("blend_time"));
    dt_ = Time::from_seconds(c.action_dt);
    const auto oh = static_cast<std::size_t>(c.obs_horizon);
    const auto img = static_cast<std::size_t>(3 * c.image_width * c.image_height);
    hist_img_.assign(oh, std::vector<std::uint8_t>(img));
    hist_pose_.assign(oh, Eigen::Isometry3d::Identity());
    hist_width_.assign(oh, 0.0);
    lowdim_.resize(oh * kPoseRowDim);
    noise_.resize(static_cast<std::size_t>(c.horizon * c.action_dim));
    actions_.resize(noise_.size());
    img_ptrs_.resize(oh);
  }

  void step(Time) override {
    const auto img = camera_.latest();
    const auto ee = ee_.latest();
    if (!img || !ee) return;
    const PolicyConfig& c = model_->config();
    if (img->width != c.image_width || img->height != c.image_height || img->channels != 3)
      throw std::runtime_error("received a " + std::to_string(img->width) + "x" +
                               std::to_string(img->height) + "x" + std::to_string(img->channels) +
                               " image; the checkpoint needs " + std::to_string(c.image_width) +
                               "x" + std::to_string(c.image_height) + " RGB8");
    // Shift the history and append the newest observation; at the start the
    // first one is repeated (as training clamps indices at 0).
    const std::size_t oh = hist_img_.size();
    const Eigen::Isometry3d pose = math::to_isometry(ee->position, ee->orientation);
    const auto g = gripper_.connected() ? gripper_.latest() : nullptr;
    const double width = g ? g->value : width_;
    if (n_seen_ == 0) {
      for (std::size_t j = 0; j < oh; ++j) push(*img, pose, width, j);
    } else {
      std::rotate(hist_img_.begin(), hist_img_.begin() + 1, hist_img_.end());
      std::rotate(hist_pose_.begin(), hist_pose_.begin() + 1, hist_pose_.end());
      std::rotate(hist_width_.begin(), hist_width_.begin() + 1, hist_width_.end());
      push(*img, pose, width, oh - 1);
    }
    ++n_seen_;
    if ((n_seen_ - 1) % static_cast<std::uint64_t>(replan_every_) != 0) return;
    ++inferences_;
    const Eigen::Isometry3d& current = hist_pose_.back();
    for (std::size_t j = 0; j < oh; ++j) {
      relative_row(current, hist_pose_[j], hist_width_[j], &lowdim_[j * kPoseRowDim]);
      img_ptrs_[j] = hist_img_[j].data();
    }
    for (float& n : noise_) n = static_cast<float>(rng().normal());
    const auto w0 = std::chrono::steady_clock::now();
    model_->predict(img_ptrs_.data(), lowdim_.data(), noise_.data(), steps_, actions_.data());
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    sum_ms_ += ms;
    max_ms_ = std::max(max_ms_, ms);
    for (float a : actions_)
      if (!std::isfinite(a)) {
        ++nonfinite_;  // never publish NaN downstream: the consumer keeps the last plan
        return;
      }
    auto plan = out_.loan();
    plan->stamp = img->stamp;  // the observation time
    plan->waypoints.resize(static_cast<std::size_t>(n_out_));
    for (int k = 0; k < n_out_; ++k) {
      auto& w = plan->waypoints[static_cast<std::size_t>(k)];
      double gw = 0.0;
      const Eigen::Isometry3d T =
          absolute_pose(current, &actions_[static_cast<std::size_t>(k * kPoseRowDim)], &gw);
      w.t = Time{img->stamp.ns + k * dt_.ns};
      w.position = T.translation();
      w.orientation = Eigen::Quaterniond(T.linear());
      w.gripper_width = std::max(0.0, gw);
      if (have_prev_ && blend_.ns > 0 && w.t.ns - img->stamp.ns < blend_.ns) {
        const math::EeTarget o = math::sample_plan(prev_, w.t);
        const double a =
            static_cast<double>(w.t.ns - img->stamp.ns) / static_cast<double>(blend_.ns);
        w.position = (1.0 - a) * o.position + a * w.position;
        w.orientation = o.orientation.slerp(a, w.orientation.normalized());
        w.gripper_width = (1.0 - a) * o.gripper_width + a * w.gripper_width;
      }
    }
    if (blend_.ns > 0) {
      prev_ = *plan;  // capacity kept after the first chunks
      have_prev_ = true;
    }
    out_.publish(std::move(plan));
    ++published_;
  }

  void stop() override {
    set_metric(name() + ".nonfinite_chunks", static_cast<double>(nonfinite_));
    // Wall-clock timings go to the log, not to metrics.json (which must be
    // identical for identical seeds).
    if (inferences_)
      log().info("inference: ", inferences_, " calls, mean ",
                 sum_ms_ / static_cast<double>(inferences_), " ms, max ", max_ms_, " ms (", steps_,
                 " DDIM steps)");
  }

 private:
  void push(const msgs::Image& img, const Eigen::Isometry3d& pose, double width, std::size_t j) {
    std::copy(img.data.begin(), img.data.end(), hist_img_[j].begin());
    hist_pose_[j] = pose;
    hist_width_[j] = width;
  }

  Input<msgs::Image> camera_;
  Input<msgs::Pose> ee_;
  Input<msgs::Scalar> gripper_;
  Output<msgs::EePlan> out_;
  std::unique_ptr<DiffusionPolicyModel> model_;
  int steps_ = 8, n_out_ = 8, replan_every_ = 6;
  double width_ = 0.02;
  Time dt_, blend_;
  msgs::EePlan prev_;
  bool have_prev_ = false;
  std::vector<std::vector<std::uint8_t>> hist_img_;
  std::vector<Eigen::Isometry3d> hist_pose_;
  std::vector<double> hist_width_;
  std::vector<float> lowdim_, noise_, actions_;
  std::vector<const std::uint8_t*> img_ptrs_;
  std::uint64_t n_seen_ = 0, inferences_ = 0, nonfinite_ = 0, published_ = 0;
  double sum_ms_ = 0.0, max_ms_ = 0.0;
};

}  // namespace amflow::policy

AMFLOW_PLUGIN(policy_diffusion, "0.1.0",
              amflow::node_type<amflow::policy::DiffusionPolicyNode>("diffusion_policy"));
