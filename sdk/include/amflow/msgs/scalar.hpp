#pragma once
#include "amflow/message.hpp"

namespace amflow::msgs {

/// One real number with a stamp; units and meaning are the port's doc.
struct Scalar {
  static constexpr std::string_view kTypeName = "amflow.msgs.Scalar";
  Time stamp;
  double value = 0.0;
  template <class L>
  static void layout(L& l) {
    l("stamp", &Scalar::stamp);
    l("value", &Scalar::value);
  }
  template <class V>
  void visit(V& v) const {
    v("value", value);
  }
};

}  // namespace amflow::msgs
