// Generates the arm's MJCF from amflow::arm::default_arm(): the one arm
// description shared with the MPC and IK. No arm constant is re-typed here.
#include <Eigen/Geometry>
#include <sstream>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/sim/scene.hpp"

#include "mjcf_text.hpp"

namespace amflow::sim {
namespace {

using mjcf::num;
using mjcf::vec;
std::string quat_from_rpy(const Eigen::Vector3d& rpy) {
  const Eigen::Quaterniond q(math::euler_zyx_to_rotation(rpy));
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

// Inertia of a solid cylinder of mass m, radius r and length l along the unit
// direction u, about its centre: the link approximated as a carbon tube
// with its servo smeared along it.
std::string cylinder_inertia(double m, double r, double l, const Eigen::Vector3d& u) {
  const double perp = m * (r * r / 4.0 + l * l / 12.0);
  const double axial = m * r * r / 2.0;
  const Eigen::Matrix3d I =
      perp * (Eigen::Matrix3d::Identity() - u * u.transpose()) + axial * u * u.transpose();
  return num(I(0, 0)) + " " + num(I(1, 1)) + " " + num(I(2, 2)) + " " + num(I(0, 1)) + " " +
         num(I(0, 2)) + " " + num(I(1, 2));
}

}  // namespace

EeMjcf ee_mjcf(const TaskGeometry& task) {
  std::ostringstream b, a;
  const double r = 0.5 * task.stick_diameter;
  const double grip = r + 0.004;  // finger inner face touches the stick when closed
  b << "<site name=\"ee\" size=\"0.005\"/>\n";
  // Palm: a 3D-printed soft-gripper body with its micro servo, ~30 g.
  b << "<geom name=\"gripper_palm\" type=\"box\" size=\"0.012 0.04 0.018\" pos=\"-0.035 0 0\" "
       "material=\"gripper\" mass=\"0.03\"/>\n";
  // The stick is held rigidly at the gripper centre (a firm grasp is assumed;
  // the fingers are simulated bodies, but the grasp is not friction-limited).
  // Hardwood dowel 20 mm: 700 kg/m^3 * pi r^2 * 0.2 m = 0.044 kg. Stiffer
  // contact (5 ms) than MuJoCo's default, like the wall.
  b << "<geom name=\"stick\" type=\"capsule\" fromto=\"-0.02 0 0 " << num(task.stick_length - r)
    << " 0 0\" size=\"" << num(r) << "\" material=\"stick\" mass=\"0.044\" "
    << "friction=\"0.4 0.005 0.0001\" solref=\"0.005 1\"/>\n";
  b << "<site name=\"stick_tip\" pos=\"" << num(task.stick_length) << " 0 0\" size=\"0.004\"/>\n";
  // OAK-1W: 120 deg diagonal field of view; for a square image that is a
  // vertical (= horizontal) fov of 2 atan(tan(60 deg) / sqrt 2) = 101 deg.
  // MuJoCo cameras look along -z with y up: -z_cam = +x_ee, y_cam = +z_ee.
  // OAK-1W housing (~20 g with its lens; the enclosure stand is left out).
  b << "<geom name=\"oak1w_housing\" class=\"vehicle_visual\" type=\"box\" size=\"0.012 0.018 "
       "0.012\" pos=\"-0.04 0 0.04\" "
       "material=\"lidar_body\" mass=\"0.02\"/>\n";
  b << "<camera name=\"ego_cam\" pos=\"-0.026 0 0.04\" xyaxes=\"0 -1 0 0 0 1\" fovy=\"101\"/>\n";
  // Fingers: 10 g printed pads on slide joints; damping 2 N s/m gives the
  // finger servo (kp 200 N/m) a 10 ms first-order response.
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const char* name = side == 0 ? "finger_left" : "finger_right";
    b << "<body name=\"" << name << "\" pos=\"0 " << num(s * grip) << " 0\">\n";
    b << "<joint name=\"" << name << "\" type=\"slide\" axis=\"0 " << num(s) << " 0\" range=\"0 "
      << num(kFingerTravel) << "\" limited=\"true\" damping=\"2\"/>\n";
    b << "<geom name=\"" << name
      << "_pad\" type=\"box\" size=\"0.025 0.004 0.012\" "
         "pos=\"-0.005 0 0\" material=\"gripper\" mass=\"0.01\"/>\n";
    b << "</body>\n";
    a << "<position name=\"" << name << "_servo\" joint=\"" << name << "\" kp=\"" << num(kFingerKp)
      << "\" ctrllimited=\"true\" ctrlrange=\"0 " << num(kFingerTravel)
      << "\" forcelimited=\"true\" forcerange=\"" << num(-kFingerForce) << " " << num(kFingerForce)
      << "\"/>\n";
  }
  return {b.str(), a.str()};
}

namespace {
// Palm back face (0.047 m behind the EE) plus the tube's end cap.
constexpr double kWristClearance = 0.065;
}  // namespace

ArmMjcf arm_mjcf(const TaskGeometry& task) {
  const arm::ArmDescription& arm = arm::default_arm();
  const ServoParams servo;
  std::ostringstream b, a;
  b << "<body name=\"arm_mount\" pos=\"" << vec(arm.mount_xyz) << "\" quat=\""
    << quat_from_rpy(arm.mount_rpy) << "\">\n";
  b << "<geom name=\"arm_mount_plate\" class=\"vehicle_visual\" type=\"box\" size=\"0.03 0.03 "
       "0.01\" material=\"aluminium\" "
       "mass=\"0\"/>\n";
  for (int i = 0; i < arm.dof(); ++i) {
    const arm::Joint& j = arm.joints[static_cast<std::size_t>(i)];
    // Where the link ends: the next joint's origin, or the EE for the last.
    const Eigen::Vector3d end = (i + 1 < arm.dof())
                                    ? arm.joints[static_cast<std::size_t>(i + 1)].origin_xyz
                                    : Eigen::Vector3d(arm.ee_xyz);
    const double len = std::max(end.norm(), 1e-3);
    const Eigen::Vector3d u =
        end.norm() > 1e-9 ? Eigen::Vector3d(end / end.norm()) : Eigen::Vector3d::UnitX();
    b << "<body name=\"" << j.name << "_link\" pos=\"" << vec(j.origin_xyz) << "\" quat=\""
      << quat_from_rpy(j.origin_rpy) << "\">\n";
    b << "<inertial pos=\"" << vec(j.link_com) << "\" mass=\"" << num(j.link_mass)
      << "\" fullinertia=\"" << cylinder_inertia(j.link_mass, j.link_radius, len, u) << "\"/>\n";
    // damping = kp * time constant makes the servo the paper's first-order
    // q' = k_q (q_ref - q) for the light links.
    b << "<joint name=\"" << j.name << "\" type=\"hinge\" axis=\"" << vec(j.axis) << "\" range=\""
      << num(j.lower) << " " << num(j.upper) << "\" limited=\"true\" damping=\""
      << num(servo.kp * arm.servo_time_constant) << "\" armature=\"" << num(servo.armature)
      << "\"/>\n";
    // Servo case (XM430: 28.5 x 34 x 46 mm), visual; its mass is in link_mass.
    b << "<geom name=\"" << j.name
      << "_servo\" class=\"vehicle_visual\" type=\"box\" size=\"0.018 0.014 0.017\" "
         "material=\"carbon\" mass=\"0\"/>\n";
    // The last tube stops behind the gripper palm (EE x = -0.047 m) so that
    // the egocentric camera sees what the handheld device's sees: gripper,
    // fingers and stick, no arm.
    const Eigen::Vector3d tube_end =
        i + 1 < arm.dof() ? end : Eigen::Vector3d(u * std::max(len - kWristClearance, 0.0));
    if (tube_end.norm() > 1e-6)
      b << "<geom name=\"" << j.name << "_tube\" type=\"capsule\" fromto=\"0 0 0 " << vec(tube_end)
        << "\" size=\"" << num(j.link_radius) << "\" material=\"aluminium\" mass=\"0\"/>\n";
    a << "<position name=\"" << j.name << "_servo\" joint=\"" << j.name << "\" kp=\""
      << num(servo.kp) << "\" ctrllimited=\"true\" ctrlrange=\"" << num(j.lower) << " "
      << num(j.upper) << "\" forcelimited=\"true\" forcerange=\"" << num(-j.max_torque) << " "
      << num(j.max_torque) << "\"/>\n";
  }
  // End-effector: gripper centre frame, x along the stick.
  const EeMjcf ee = ee_mjcf(task);
  b << "<body name=\"ee\" pos=\"" << vec(arm.ee_xyz) << "\" quat=\"" << quat_from_rpy(arm.ee_rpy)
    << "\">\n"
    << ee.contents;
  a << ee.actuators;
  b << "</body>\n";  // ee
  for (int i = 0; i < arm.dof(); ++i) b << "</body>\n";
  b << "</body>\n";  // mount
  return {b.str(), a.str()};
}

}  // namespace amflow::sim
