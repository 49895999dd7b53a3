#pragma once
#include <cstdint>
#include <vector>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// An image, row-major, top row first, interleaved channels.
struct Image {
  static constexpr std::string_view kTypeName = "amflow.msgs.Image";
  Time stamp;                      ///< exposure time
  int width = 0;                   ///< pixels
  int height = 0;                  ///< pixels
  int channels = 3;                ///< 3 = RGB8, 1 = MONO8
  std::vector<std::uint8_t> data;  ///< height * width * channels bytes
  template <class L>
  static void layout(L& l) {
    l("stamp", &Image::stamp);
    l("width", &Image::width);
    l("height", &Image::height);
    l("channels", &Image::channels);
    l("data", &Image::data);
  }
  template <class V>
  void visit(V& v) const {
    v("width", width);
    v("height", height);
  }
};

}  // namespace amflow::msgs
