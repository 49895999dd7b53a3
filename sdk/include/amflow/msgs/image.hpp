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
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &Image::stamp, {.unit = "s", .record = Record::kNo});
    f("width", &Image::width, {.unit = "px"});
    f("height", &Image::height, {.unit = "px"});
    f("channels", &Image::channels, {.unit = "1", .record = Record::kNo});
    f("data", &Image::data, {.record = Record::kNo});
  }
};

}  // namespace amflow::msgs
