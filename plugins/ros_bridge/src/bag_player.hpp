#pragma once
// The `bag_player` node: a ROS 1 bag's topics replayed as amflow outputs in
// node time (docs/ros.md, "Replaying a bag"). C++20 with no ROS header: it
// reads through BagReader (bag.hpp) and maps with from_plain()
// (amflow_adapter.hpp).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amflow/ros_bridge/bag.hpp"
#include "amflow/sdk.hpp"

namespace amflow::ros_bridge {

/// Replays a bag's topics on fixed typed outputs, deterministically: at node
/// time t it publishes, per output in bag order, every message due at or
/// before t, restamped onto node time.
class BagPlayer final : public Node {
 public:
  static void describe(NodeSpec& s);
  BagPlayer();
  ~BagPlayer() override;

  void configure() override;
  void step(Time now) override;
  void stop() override;

  /// One output's messages, read at configure (bag_player.cpp).
  struct Track;

 private:
  class BagTopics;
  struct Plan;

  // configure()'s steps, in order (bag_player.cpp).
  std::string who() const;  ///< "bag_player '<name>': ", the start of every error
  ConvertOptions read_options();
  std::unique_ptr<BagReader> open_bag(const ConvertOptions& co) const;
  void report_recovery(const BagRecovery& r);
  std::unique_ptr<Track> make_track(std::size_t output_index) const;
  Plan plan_tracks(const BagTopics& topics);
  std::string joints_reference_topic(const BagTopics& topics,
                                     const std::string& joints_topic) const;
  std::string command_joints_topic(const BagTopics& topics, const std::string& command_topic) const;
  void read_single_topics(const BagReader& reader, const Plan& plan);
  void read_paired_topics(const BagReader& reader, const Plan& plan) const;
  void place_on_node_time();

  std::vector<std::unique_ptr<Track>> tracks_;
  std::string bag_path_;
  bool end_run_ = false;
  bool ended_ = false;
  std::int64_t origin_ns_ = 0;    ///< bag stamp of node time 0
  std::int64_t last_due_ns_ = 0;  ///< node time of the last message
  std::uint64_t conversion_errors_ = 0;
  std::size_t cloud_points_dropped_ = 0;
};

}  // namespace amflow::ros_bridge
