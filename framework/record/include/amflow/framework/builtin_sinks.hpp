#pragma once
/// @file
/// The framework's own sinks (sdk: amflow/sink.hpp): run.db's series and the
/// episode video. A plugin's sinks (the ROS bag of ros_bridge) implement the
/// same interface.

#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/recorder.hpp"
#include "amflow/framework/video.hpp"
#include "amflow/sink.hpp"

namespace amflow {

/// run.db's series: the pipeline's `record:` outputs, flattened into
/// `recorder` in the order of `record:` (the run folder writes them).
class RecordSink final : public Sink {
 public:
  RecordSink(const ResolvedGraph& g, Recorder& recorder) : g_(g), recorder_(recorder) {}
  static void describe(SinkSpec& s);
  void open(SinkContext& ctx) override;
  void on_message(std::size_t tap, std::shared_ptr<const void> msg) override {
    ports_[tap]->deliver(std::move(msg));
  }
  SinkReport finish(Time) override { return {}; }

 private:
  const ResolvedGraph& g_;
  Recorder& recorder_;
  std::vector<InputPortImpl*> ports_;
};

/// `--video`: RUN/video.mp4, the views of the pipeline's `video:` section
/// with time, phase and success overlaid (VideoRecorder).
class VideoSink final : public Sink {
 public:
  explicit VideoSink(const ResolvedGraph& g) : g_(g) {}
  ~VideoSink() override;
  static void describe(SinkSpec& s);
  /// @throws SinkOptionError if the pipeline has no `video:` section,
  /// std::runtime_error if this machine cannot encode MP4.
  void open(SinkContext& ctx) override;
  void on_message(std::size_t tap, std::shared_ptr<const void> msg) override {
    ports_[tap]->deliver(std::move(msg));
  }
  SinkReport finish(Time end) override;

 private:
  const ResolvedGraph& g_;
  std::unique_ptr<VideoRecorder> video_;
  std::vector<InputPortImpl*> ports_;
  std::filesystem::path file_;
};

/// The index in `ctx.outputs()` of `topic` ("node.output"). @throws
/// std::invalid_argument if no output is called so.
std::size_t output_index(const SinkContext& ctx, const std::string& topic);

}  // namespace amflow
