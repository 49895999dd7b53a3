#pragma once
/// @file
/// In-memory recording of selected outputs, flattened to numeric columns.

#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/ports_impl.hpp"
#include "amflow/message.hpp"

namespace amflow {

/// The time series of one recorded output.
struct Series {
  std::string topic;                 ///< "node.output"
  std::string type;                  ///< message type name
  std::vector<std::string> columns;  ///< from the first message's fields
  std::vector<double> t;             ///< message stamps, s
  std::vector<double> values;        ///< row-major, columns.size() per row (NaN if missing)
  std::size_t rows() const { return t.size(); }
};

/// Collects series; the run directory writes them to run.db.
class Recorder {
 public:
  /// Creates the input port that records `topic`; connect it to the output.
  InputPortImpl& add(const std::string& topic, const MessageType& type);
  const std::vector<std::unique_ptr<Series>>& series() const { return series_; }

 private:
  class Tap;
  std::vector<std::unique_ptr<Series>> series_;
  std::vector<std::unique_ptr<InputPortImpl>> taps_;
};

/// Column names of a message's fields: "p.x", "q_ref[2]", ... (exposed for tests).
std::vector<std::string> field_columns(const MessageType& type, const void* msg);

}  // namespace amflow
