// The `bag` sink: `amflow run --bag` writes RUN/run.bag, a ROS 1 bag of the
// recorded outputs and the sensors (BagRecorder; docs/ros.md, "Recording a
// run as a bag").
#include "bag_sink.hpp"

#include <cstdio>
#include <sstream>

namespace amflow::ros_bridge {

namespace {

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

BagSink::~BagSink() = default;

void BagSink::describe(SinkSpec& s) {
  s.doc(
      "Write run.bag, a ROS 1 bag of the recorded outputs and the sensors, with images' "
      "pixels and clouds' points (docs/ros.md)");
  s.option("compression", "lz4", "The bag's chunk compression", {"none", "lz4", "bz2"});
  s.option("topics", "", "Record these outputs (NODE.OUTPUT,...) instead of the default ones");
}

void BagSink::open(SinkContext& ctx) {
  const std::string compression = std::get<std::string>(ctx.option("compression"));
  std::vector<std::string> skipped;
  std::vector<BagOutput> outs;
  try {
    outs = bag_outputs(ctx.outputs(), split_list(std::get<std::string>(ctx.option("topics"))),
                       &skipped);
  } catch (const std::invalid_argument& e) {
    throw SinkOptionError("topics", e.what());
  }
  if (outs.empty())
    throw SinkOptionError("topics",
                          "--bag: the pipeline has no output with a ROS type to record; name "
                          "some with --bag-topics NODE.OUTPUT,...");
  compression_ = compression;
  file_ = ctx.run_dir() / "run.bag";
  const std::vector<BagStaticTransform> statics = bag_static_transforms(ctx);
  try {
    recorder_ = std::make_unique<BagRecorder>(outs, file_, compression, ctx.realtime(), statics);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("--bag: ") + e.what());
  }
  for (const BagOutput& o : recorder_->outputs()) ctx.tap(o.output);
  std::string line = "bag: recording";
  for (const BagOutput& o : recorder_->outputs()) line += " " + o.topic;
  ctx.log(line);
  for (const BagStaticTransform& x : statics)
    ctx.log("bag: /tf_static " + x.parent + " -> " + x.child + " from " + x.source);
  if (!skipped.empty()) {
    line = "bag: not recorded (no ROS type):";
    for (const std::string& k : skipped) line += " " + k;
    ctx.log(line);
  }
}

void BagSink::on_message(std::size_t tap, std::shared_ptr<const void> msg) {
  recorder_->on_message(tap, std::move(msg));
}

SinkReport BagSink::finish(Time) {
  const BagStats bs = recorder_->finish();
  char line[300];
  std::snprintf(
      line, sizeof line, "bag: %s, %llu messages from %zu outputs, %.1f MB (%s), %.2f s writing%s",
      file_.c_str(), static_cast<unsigned long long>(bs.messages), bs.per_topic.size(),
      static_cast<double>(bs.bytes) / 1e6, compression_.c_str(), bs.write_seconds,
      bs.dropped ? (", " + std::to_string(bs.dropped) + " messages dropped").c_str() : "");
  SinkReport r{line, {}};
  if (bs.skipped)
    r.warnings.push_back(
        "bag: " + std::to_string(bs.skipped) +
        " messages did not convert and are not in the bag; the first: " + bs.skip_reason);
  return r;
}

}  // namespace amflow::ros_bridge
