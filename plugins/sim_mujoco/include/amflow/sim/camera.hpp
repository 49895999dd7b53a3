#pragma once
/// @file
/// The egocentric RGB camera (OAK-1W-like), rendered offscreen by MuJoCo
/// through an OSMesa software GL context (headless).

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "amflow/msgs/image.hpp"

namespace amflow::sim {

struct CameraParams {
  int width = 96;      ///< pixels (the policy's input size)
  int height = 96;     ///< pixels
  double rate = 15.0;  ///< Hz (the policy runs at ~10 Hz; 15 leaves margin)
};

/// Renders one MuJoCo camera into msgs::Image (RGB8, top row first).
/// Owns its OSMesa context, made current for each render, so several
/// renderers may live in one thread. Not thread-safe.
class CameraRenderer {
 public:
  /// @throws std::runtime_error if no GL context can be created (message
  /// says so) or if `camera` is not in the model.
  CameraRenderer(const mjModel* m, const std::string& camera, const CameraParams& p);
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  /// Renders the scene as in `d` (kinematics must be current).
  void render(mjData* d, Time stamp, msgs::Image& out);
  const CameraParams& params() const { return p_; }

 private:
  struct Gl;
  const mjModel* m_;
  CameraParams p_;
  std::unique_ptr<Gl> gl_;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption opt_;
  mjrContext con_;
  std::unique_ptr<unsigned char[]> rgb_;
};

}  // namespace amflow::sim
