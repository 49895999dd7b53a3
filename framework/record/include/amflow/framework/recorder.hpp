#pragma once
/// @file
/// Recording of selected outputs, flattened to numeric columns: in memory,
/// and handed over to run.db while the run goes (drain()).

#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/ports_impl.hpp"
#include "amflow/message.hpp"

namespace amflow {

/// The time series of one recorded output.
struct Series {
  std::string topic;                 ///< "node.output"
  std::string type;                  ///< message type name
  std::vector<std::string> columns;  ///< from the first message's fields
  /// Per column: the unit and frame its message's fields() declare ("" if none).
  std::vector<std::string> units, frames;
  std::string port_unit;       ///< replaces kUnitOfPort in `units`
  std::vector<double> t;       ///< message stamps, s
  std::vector<double> values;  ///< row-major, columns.size() per row (NaN if missing)
  /// Rows held in memory (all of them unless the recorder drops drained rows).
  std::size_t rows() const { return t.size(); }
  std::size_t drained = 0;  ///< rows already handed over by Recorder::drain
};

/// The rows of one series handed over by Recorder::drain.
struct SeriesRows {
  std::size_t series = 0;  ///< index in Recorder::series()
  std::vector<double> t, values;
};

/// Collects series; the run directory writes them to run.db.
class Recorder {
 public:
  /// Creates the input port that records `topic`; connect it to the output.
  /// `port_unit` (the output's OutputOptions::unit) is the unit of the
  /// fields whose unit is their port's (msgs::Scalar's value).
  InputPortImpl& add(const std::string& topic, const MessageType& type,
                     const std::string& port_unit = "");
  /// Adds a tap for each of the pipeline's `record:` outputs to `taps`
  /// (EngineOptions::taps), in the order of `record:`.
  void tap_recorded(const ResolvedGraph& g,
                    std::vector<std::pair<ResolvedRecord, InputPortImpl*>>& taps);
  const std::vector<std::unique_ptr<Series>>& series() const { return series_; }
  /// Appends to `out` the rows recorded since the last drain (series with
  /// new rows only). With keep_in_memory(false) the drained rows leave
  /// memory (a long run's memory stays bounded); by default they stay, for
  /// tests and callers that read series() after the run.
  void drain(std::vector<SeriesRows>& out);
  void keep_in_memory(bool keep) { keep_ = keep; }

 private:
  class Tap;
  std::vector<std::unique_ptr<Series>> series_;
  std::vector<std::unique_ptr<InputPortImpl>> taps_;
  bool keep_ = true;
};

/// One recorded column of a message: its name ("p.x", "q_ref[2]",
/// "num_points"), and the unit and frame of the field it comes from.
struct FieldColumn {
  std::string name, unit, frame;
};

/// The recorded columns of a message (of `type`), in order.
std::vector<FieldColumn> field_column_info(const MessageType& type, const void* msg);

/// Column names of a message's fields: "p.x", "q_ref[2]", ... (exposed for tests).
std::vector<std::string> field_columns(const MessageType& type, const void* msg);

}  // namespace amflow
