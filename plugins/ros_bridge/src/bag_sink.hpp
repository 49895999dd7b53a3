#pragma once
// The `bag` sink of ros_bridge (amflow run --bag): see bag_sink.cpp.
#include <filesystem>
#include <memory>
#include <string>

#include "amflow/sink.hpp"
#include "bag_recorder.hpp"

namespace amflow::ros_bridge {

class BagSink final : public Sink {
 public:
  ~BagSink() override;
  static void describe(SinkSpec& s);
  void open(SinkContext& ctx) override;
  void on_message(std::size_t tap, std::shared_ptr<const void> msg) override;
  SinkReport finish(Time end) override;

 private:
  std::unique_ptr<BagRecorder> recorder_;
  std::filesystem::path file_;
  std::string compression_;
};

}  // namespace amflow::ros_bridge
