#pragma once
/// @file
/// Pose and base-state series of a run folder as TUM trajectory files (what
/// evo, the TUM RGB-D tools and most SLAM evaluation scripts read): one line
/// per sample, `t x y z qx qy qz qw`, space separated, t in s, position in m,
/// the orientation as a unit quaternion (Hamilton, qw >= 0), world frame.
/// docs/estimation.md gives the evo command that reproduces amflow's ATE.

#include <filesystem>
#include <string>
#include <vector>

namespace amflow {

struct TumFile {
  std::string topic;
  std::filesystem::path file;
  std::size_t rows = 0;     ///< lines written
  std::size_t skipped = 0;  ///< samples with a non-finite value, or before `from`
  /// The bag_player node whose bag's stamps t is in; empty: the run's time.
  std::string bag_node;
};

/// Writes `out_dir`/<topic>.tum for each of `topics` (empty: every series of
/// type amflow.msgs.BaseState or amflow.msgs.Pose) of the run folder, keeping
/// the samples at run time t >= `from` (s). A file is written under a
/// temporary name and renamed, so none is ever half-written.
///
/// `stamps` is the time of the files' t: "node", the run's (s from its
/// start); "bag", the stamps of the bag that the run's bag_player node
/// replayed (its messages' header stamps, ROS time: s since the Unix epoch
/// for a robot's recording), so that the files associate with other tools'
/// of the same recording; "bag:<node>" names the node when there are
/// several. Bag stamps are exact to the ns: the run time plus the bag time of
/// run time 0, which bag_player records as the metrics
/// <node>.bag_time_origin.sec and <node>.bag_time_origin.nsec.
/// @throws std::runtime_error naming the run folder and the series: a topic
/// it does not record (with the pose series it does), a series of another
/// type, no pose series at all; or `stamps` not one of those (for "bag", a
/// run that replays no bag, or several).
std::vector<TumFile> export_tum(const std::filesystem::path& run_folder,
                                const std::filesystem::path& out_dir,
                                const std::vector<std::string>& topics, double from = 0.0,
                                const std::string& stamps = "node");

}  // namespace amflow
