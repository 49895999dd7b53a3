// The plugin module exports a valid manifest whose node describes the ports
// the brief asks for (read with dlopen directly, without the engine).
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "amflow/plugin.hpp"

TEST(SimPlugin, ManifestDescribesTheMujocoSimNode) {
  void* h = dlopen(AMFLOW_SIM_PLUGIN_PATH, RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(h, nullptr) << dlerror();
  const auto* m = static_cast<const amflow::PluginManifest*>(dlsym(h, "amflow_plugin_manifest"));
  ASSERT_NE(m, nullptr) << dlerror();
  EXPECT_EQ(m->magic, amflow::kManifestMagic);
  EXPECT_EQ(m->abi_version, AMFLOW_SDK_ABI_VERSION);
  EXPECT_STREQ(m->plugin_name, "sim_mujoco");
  ASSERT_EQ(m->num_node_types, 2u);
  EXPECT_STREQ(m->node_types[0].name, "mujoco_sim");
  EXPECT_STREQ(m->node_types[1].name, "handheld_sim");
  amflow::NodeSpec spec;
  m->node_types[0].describe(spec);
  std::set<std::string> outs;
  for (const auto& p : spec.outputs()) outs.insert(p.name);
  EXPECT_EQ(outs, (std::set<std::string>{"imu", "lidar", "mocap", "joints", "camera",
                                         "scene_camera", "ground_truth", "ee_pose", "task"}));
  ASSERT_FALSE(spec.inputs().empty());
  EXPECT_EQ(spec.inputs()[0].name, "command");
  EXPECT_FALSE(spec.inputs()[0].options.required);
  EXPECT_FALSE(spec.inputs()[0].options.feedthrough);
  EXPECT_EQ(spec.inputs()[0].type->name, "amflow.msgs.WholeBodyCommand");
  amflow::NodeSpec hand;
  m->node_types[1].describe(hand);
  std::set<std::string> hand_outs;
  for (const auto& p : hand.outputs()) hand_outs.insert(p.name);
  EXPECT_EQ(hand_outs, (std::set<std::string>{"camera", "ee_pose", "gripper", "task"}));
  ASSERT_EQ(hand.inputs().size(), 1u);
  EXPECT_EQ(hand.inputs()[0].type->name, "amflow.msgs.EePlan");
  EXPECT_FALSE(hand.inputs()[0].options.feedthrough);
  // Only the manifest is exported (hidden visibility).
  EXPECT_EQ(dlsym(h, "_ZN6amflow3sim9SimulatorC1ERKNS0_9SimConfigE"), nullptr);
  // Not dlclose'd: objects of a plugin may outlive it (GNU unique symbols).
}
