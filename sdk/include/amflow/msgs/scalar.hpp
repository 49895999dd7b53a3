#pragma once
#include "amflow/message.hpp"

namespace amflow::msgs {

/// One real number with a stamp; units and meaning are the port's doc.
struct Scalar {
  static constexpr std::string_view kTypeName = "amflow.msgs.Scalar";
  Time stamp;
  double value = 0.0;
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &Scalar::stamp, {.unit = "s", .record = Record::kNo});
    f("value", &Scalar::value, {.unit = kUnitOfPort});
  }
};

}  // namespace amflow::msgs
