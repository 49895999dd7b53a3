#include "amflow/sim/camera.hpp"

#include <GL/osmesa.h>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "amflow/sim/mujoco_errors.hpp"

namespace amflow::sim {

struct CameraRenderer::Gl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> buffer;  // OSMesa's window buffer (unused: we render to MuJoCo's FBO)
  int w = 0, h = 0;
  void make_current() {
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw std::runtime_error("sim_mujoco camera: OSMesaMakeCurrent failed");
  }
};

CameraRenderer::CameraRenderer(const mjModel* m, const std::string& camera, const CameraParams& p)
    : m_(m), p_(p), gl_(std::make_unique<Gl>()) {
  const int cam_id = mj_name2id(m, mjOBJ_CAMERA, camera.c_str());
  if (cam_id < 0) throw std::runtime_error("sim_mujoco camera: no camera named '" + camera + "'");
  gl_->w = p.width;
  gl_->h = p.height;
  gl_->buffer.resize(static_cast<std::size_t>(p.width * p.height * 4));
  gl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!gl_->ctx)
    throw std::runtime_error(
        "sim_mujoco camera: cannot create an OSMesa GL context (is libOSMesa installed?)");
  gl_->make_current();
  // Software rendering: no shadow map, no multisampling (the model's
  // <visual> says so too; enforce it for any model).
  mjModel* mm = const_cast<mjModel*>(m);
  mm->vis.quality.shadowsize = 0;
  mm->vis.quality.offsamples = 0;
  // Clip planes are relative to the model's extent (~50 m with the ground):
  // MuJoCo's default near plane would be ~0.5 m and hide the stick and the
  // gripper. Near 1 cm, far 100 m, in metres.
  if (mm->stat.extent > 0) {
    mm->vis.map.znear = static_cast<float>(0.01 / mm->stat.extent);
    mm->vis.map.zfar = static_cast<float>(100.0 / mm->stat.extent);
  }
  if (mm->vis.global.offwidth < p.width) mm->vis.global.offwidth = p.width;
  if (mm->vis.global.offheight < p.height) mm->vis.global.offheight = p.height;
  mjv_defaultScene(&scn_);
  mjv_defaultCamera(&cam_);
  mjv_defaultOption(&opt_);
  // Sites are frames, not things a camera sees.
  for (int g = 0; g < mjNGROUP; ++g) opt_.sitegroup[g] = 0;
  mjr_defaultContext(&con_);
  mjv_makeScene(m, &scn_, 2000);
  throw_on_mujoco_errors();
  try {
    mjr_makeContext(m, &con_, mjFONTSCALE_100);
  } catch (const MujocoError& e) {
    mjv_freeScene(&scn_);
    OSMesaDestroyContext(gl_->ctx);
    gl_->ctx = nullptr;
    const std::string what = e.what();
    if (what.find("gladLoadGL") == std::string::npos) throw;
    // Measured: libGLX loaded into the process before this plugin (OpenCV's
    // libraries bring it; libtorch brings those) takes MuJoCo's GL entry
    // points, and its OSMesa context gets none.
    throw std::runtime_error(
        "sim_mujoco camera: " + what +
        ": MuJoCo could not load OpenGL for its OSMesa context, because a plugin loaded "
        "before sim_mujoco brought libGLX into the process (OpenCV's libraries do; "
        "policy_diffusion brings them through libtorch). List sim_mujoco first in the "
        "pipeline's `plugins:`");
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  if (con_.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("sim_mujoco camera: offscreen framebuffer not available");
  cam_.type = mjCAMERA_FIXED;
  cam_.fixedcamid = cam_id;
  rgb_ = std::make_unique<unsigned char[]>(static_cast<std::size_t>(3 * p.width * p.height));
}

CameraRenderer::~CameraRenderer() {
  if (gl_ && gl_->ctx) {
    gl_->make_current();
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    OSMesaDestroyContext(gl_->ctx);
  }
}

void CameraRenderer::render(mjData* d, Time stamp, msgs::Image& out) {
  gl_->make_current();
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  const mjrRect vp{0, 0, p_.width, p_.height};
  mjv_updateScene(m_, d, &opt_, nullptr, &cam_, mjCAT_ALL, &scn_);
  mjr_render(vp, &scn_, &con_);
  mjr_readPixels(rgb_.get(), nullptr, vp, &con_);
  out.stamp = stamp;
  out.width = p_.width;
  out.height = p_.height;
  out.channels = 3;
  out.data.resize(static_cast<std::size_t>(3 * p_.width * p_.height));
  // OpenGL's rows are bottom-up; the message's are top-down.
  const std::size_t row = static_cast<std::size_t>(3 * p_.width);
  for (int y = 0; y < p_.height; ++y)
    std::memcpy(out.data.data() + static_cast<std::size_t>(y) * row,
                rgb_.get() + static_cast<std::size_t>(p_.height - 1 - y) * row, row);
}

}  // namespace amflow::sim
