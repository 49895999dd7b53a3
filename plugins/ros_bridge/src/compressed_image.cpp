// sensor_msgs/CompressedImage through libjpeg(-turbo) and libpng: no OpenCV,
// which must stay out of processes that render MuJoCo.

// jpeglib.h uses FILE and size_t without including <cstdio>: it comes first.
// clang-format off
#include <cstdio>
#include <jpeglib.h>
// clang-format on
#include <png.h>

#include <csetjmp>
#include <cstdlib>
#include <cstring>
#include <string>

#include "amflow/ros_bridge/convert.hpp"

namespace amflow::ros_bridge {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

// libjpeg reports errors through error_exit, which must not return; it
// longjmps back here. Only trivially destructible objects live between
// setjmp and the calls that may jump.
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char text[JMSG_LENGTH_MAX];
};

void jpeg_error_exit(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->text);
  std::longjmp(err->jump, 1);
}

// Everything libjpeg touches between setjmp and a longjmp lives in this
// caller-owned object, not in locals, whose values a longjmp would leave
// indeterminate.
struct JpegEncode {
  JpegError err;
  jpeg_compress_struct cinfo;
  unsigned char* buffer = nullptr;  // malloc'ed by libjpeg: free with std::free
  unsigned long size = 0;
};

bool jpeg_encode(const std::uint8_t* pixels, int width, int height, int channels, int quality,
                 JpegEncode* s) {
  s->cinfo.err = jpeg_std_error(&s->err.mgr);
  s->err.mgr.error_exit = jpeg_error_exit;
  if (setjmp(s->err.jump)) {
    jpeg_destroy_compress(&s->cinfo);
    return false;
  }
  jpeg_create_compress(&s->cinfo);
  jpeg_mem_dest(&s->cinfo, &s->buffer, &s->size);
  s->cinfo.image_width = static_cast<JDIMENSION>(width);
  s->cinfo.image_height = static_cast<JDIMENSION>(height);
  s->cinfo.input_components = channels;
  s->cinfo.in_color_space = channels == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&s->cinfo);
  jpeg_set_quality(&s->cinfo, quality, TRUE);
  jpeg_start_compress(&s->cinfo, TRUE);
  const auto stride = static_cast<std::size_t>(width) * channels;
  while (s->cinfo.next_scanline < s->cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(pixels + s->cinfo.next_scanline * stride);
    jpeg_write_scanlines(&s->cinfo, &row, 1);
  }
  jpeg_finish_compress(&s->cinfo);
  jpeg_destroy_compress(&s->cinfo);
  return true;
}

struct JpegDecode {
  JpegError err;
  jpeg_decompress_struct cinfo;
};

// Decodes into `out`; false with s->err.text set. `out` is resized before
// the scanlines are read; no C++ exception can cross libjpeg's frames
// (resize happens between libjpeg calls).
bool jpeg_decode(const std::uint8_t* data, std::size_t size, ImageData* out, JpegDecode* s) {
  s->cinfo.err = jpeg_std_error(&s->err.mgr);
  s->err.mgr.error_exit = jpeg_error_exit;
  if (setjmp(s->err.jump)) {
    jpeg_destroy_decompress(&s->cinfo);
    return false;
  }
  jpeg_create_decompress(&s->cinfo);
  jpeg_mem_src(&s->cinfo, data, static_cast<unsigned long>(size));
  jpeg_read_header(&s->cinfo, TRUE);
  const bool gray = s->cinfo.num_components == 1;
  s->cinfo.out_color_space = gray ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_start_decompress(&s->cinfo);
  out->width = static_cast<int>(s->cinfo.output_width);
  out->height = static_cast<int>(s->cinfo.output_height);
  out->channels = gray ? 1 : 3;
  const auto stride = static_cast<std::size_t>(s->cinfo.output_width) * out->channels;
  out->data.resize(stride * s->cinfo.output_height);
  while (s->cinfo.output_scanline < s->cinfo.output_height) {
    JSAMPROW row = out->data.data() + s->cinfo.output_scanline * stride;
    jpeg_read_scanlines(&s->cinfo, &row, 1);
  }
  jpeg_finish_decompress(&s->cinfo);
  jpeg_destroy_decompress(&s->cinfo);
  return true;
}

}  // namespace

bool to_ros(const ImageData& in, const ResolvedOptions& o, sensor_msgs::CompressedImage* out,
            std::string* why) {
  if (in.channels != 1 && in.channels != 3)
    return fail(why, "sensor_msgs/CompressedImage: " + std::to_string(in.channels) +
                         " channels (1 or 3 are written)");
  if (in.width <= 0 || in.height <= 0 ||
      in.data.size() != static_cast<std::size_t>(in.width) * in.height * in.channels)
    return fail(why, "sensor_msgs/CompressedImage: data holds " + std::to_string(in.data.size()) +
                         " bytes, not width * height * channels = " + std::to_string(in.width) +
                         " * " + std::to_string(in.height) + " * " + std::to_string(in.channels));
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.camera_frame;
  if (o.compressed_png) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = static_cast<png_uint_32>(in.width);
    image.height = static_cast<png_uint_32>(in.height);
    image.format = in.channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
    png_alloc_size_t size = 0;
    if (!png_image_write_to_memory(&image, nullptr, &size, 0, in.data.data(), 0, nullptr))
      return fail(why, std::string("sensor_msgs/CompressedImage: PNG: ") + image.message);
    out->data.resize(size);
    if (!png_image_write_to_memory(&image, out->data.data(), &size, 0, in.data.data(), 0, nullptr))
      return fail(why, std::string("sensor_msgs/CompressedImage: PNG: ") + image.message);
    out->data.resize(size);
    out->format = "png";
    return true;
  }
  JpegEncode s;
  const bool ok =
      jpeg_encode(in.data.data(), in.width, in.height, in.channels, o.raw.jpeg_quality, &s);
  if (ok) out->data.assign(s.buffer, s.buffer + s.size);
  std::free(s.buffer);
  if (!ok) return fail(why, std::string("sensor_msgs/CompressedImage: JPEG: ") + s.err.text);
  out->format = "jpeg";
  return true;
}

bool from_ros(const sensor_msgs::CompressedImage& in, const ResolvedOptions& o, ImageData* out,
              std::string* why) {
  const std::string where = "sensor_msgs/CompressedImage (frame '" + in.header.frame_id +
                            "', format '" + in.format + "')";
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  const auto& d = in.data;
  if (d.size() >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) {
    JpegDecode s;
    if (!jpeg_decode(d.data(), d.size(), out, &s))
      return fail(why, where + ": JPEG: " + s.err.text);
    return true;
  }
  if (d.size() >= 8 && png_sig_cmp(d.data(), 0, 8) == 0) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&image, d.data(), d.size()))
      return fail(why, where + ": PNG: " + image.message);
    const bool gray = (image.format & PNG_FORMAT_FLAG_COLOR) == 0;
    image.format = gray ? PNG_FORMAT_GRAY : PNG_FORMAT_RGB;
    out->width = static_cast<int>(image.width);
    out->height = static_cast<int>(image.height);
    out->channels = gray ? 1 : 3;
    out->data.resize(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, out->data.data(), 0, nullptr)) {
      const std::string text = image.message;
      png_image_free(&image);
      return fail(why, where + ": PNG: " + text);
    }
    return true;
  }
  return fail(why,
              where + ": data is neither JPEG nor PNG (" + std::to_string(d.size()) + " bytes)");
}

}  // namespace amflow::ros_bridge
