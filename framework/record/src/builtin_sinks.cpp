#include "amflow/framework/builtin_sinks.hpp"

#include <cstdio>
#include <stdexcept>

namespace amflow {

std::size_t output_index(const SinkContext& ctx, const std::string& topic) {
  const auto& outs = ctx.outputs();
  for (std::size_t i = 0; i < outs.size(); ++i)
    if (outs[i].topic() == topic) return i;
  throw std::invalid_argument("no output '" + topic + "' in the pipeline");
}

void RecordSink::describe(SinkSpec& s) {
  s.doc("run.db's series: the pipeline's record: outputs, committed while the run goes");
}

void RecordSink::open(SinkContext& ctx) {
  for (const ResolvedRecord& rec : g_.record) {
    ctx.tap(output_index(ctx, rec.topic));
    const PortSpec& spec = g_.nodes[rec.node].type->spec.outputs()[rec.port];
    ports_.push_back(&recorder_.add(rec.topic, *spec.type, spec.unit));
  }
}

VideoSink::~VideoSink() = default;

void VideoSink::describe(SinkSpec& s) {
  s.doc(
      "Write video.mp4: the views the pipeline's 'video:' section names, with time, phase "
      "and success");
}

void VideoSink::open(SinkContext& ctx) {
  const ResolvedVideo& v = g_.video;
  if (!v.present)
    throw SinkOptionError("", g_.pipeline->file.string() +
                                  ": --video: the pipeline has no 'video:' section saying what "
                                  "to film; add one, e.g.\n  video: {views: [sim.camera], "
                                  "status: sim.task}\n(docs/pipelines.md, \"Episode videos\")");
  if (const std::string why = VideoRecorder::check_encoder(ctx.run_dir()); !why.empty())
    throw std::runtime_error("--video: " + why);
  file_ = ctx.run_dir() / "video.mp4";
  video_ = std::make_unique<VideoRecorder>(
      v, file_,
      ctx.pipeline_name() + (ctx.variant().empty() ? "" : " variant " + ctx.variant()) + ", seed " +
          std::to_string(ctx.seed()),
      ctx.realtime());
  for (std::size_t i = 0; i < v.views.size(); ++i) {
    ctx.tap(output_index(ctx, v.views[i].topic));
    ports_.push_back(&video_->view_input(i));
  }
  if (v.has_status) {
    ctx.tap(output_index(ctx, v.status.topic));
    ports_.push_back(&video_->status_input());
  }
}

SinkReport VideoSink::finish(Time end) {
  const VideoStats vs = video_->finish(end);
  char line[300];
  std::snprintf(line, sizeof line,
                "video: %s, %llu frames at %g fps, %dx%d, %s, %.2f s composing and encoding%s",
                file_.c_str(), static_cast<unsigned long long>(vs.frames), g_.video.fps, vs.width,
                vs.height, vs.codec == "avc1" ? "H.264" : "MPEG-4 part 2", vs.encode_seconds,
                vs.dropped ? (", " + std::to_string(vs.dropped) + " frames dropped").c_str() : "");
  return {line, {}};
}

}  // namespace amflow
