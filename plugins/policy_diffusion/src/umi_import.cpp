#include "amflow/policy/umi_import.hpp"

#include <blosc.h>
#include <jxl/decode.h>
#include <zip.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "amflow/math/rotation.hpp"

namespace amflow::policy {
namespace fs = std::filesystem;

namespace {

// ------------------------------------------------------------------ store

// A zarr store: a directory of keys, or a zip of them (zarr's ZipStore: the
// keys at the zip's root).
class Store {
 public:
  explicit Store(const std::string& path) : path_(path) {
    if (fs::is_directory(path)) return;
    if (!fs::exists(path)) throw std::runtime_error("UMI store '" + path + "' does not exist");
    int err = 0;
    zip_ = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
    if (!zip_) {
      zip_error_t e;
      zip_error_init_with_code(&e, err);
      const std::string why = zip_error_strerror(&e);
      zip_error_fini(&e);
      throw std::runtime_error("UMI store '" + path +
                               "' is neither a zarr directory nor a zip: " + why);
    }
  }
  ~Store() {
    if (zip_) zip_discard(zip_);
  }
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return path_; }

  /// The value of `key`, or nothing if the store has none. At most
  /// `max_bytes`: a larger entry is an error (a corrupt size, not data).
  std::optional<std::string> get(const std::string& key, std::uint64_t max_bytes) const {
    if (!zip_) {
      const fs::path p = fs::path(path_) / key;
      std::error_code ec;
      if (!fs::is_regular_file(p, ec)) return std::nullopt;
      const auto size = fs::file_size(p, ec);
      if (ec || size > max_bytes) too_big(key, size, max_bytes);
      std::ifstream f(p, std::ios::binary);
      std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      if (!f && !f.eof()) throw std::runtime_error(where(key) + ": cannot be read");
      return s;
    }
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat(zip_, key.c_str(), 0, &st) != 0) return std::nullopt;
    if (!(st.valid & ZIP_STAT_SIZE) || st.size > max_bytes) too_big(key, st.size, max_bytes);
    zip_file_t* f = zip_fopen(zip_, key.c_str(), 0);
    if (!f) throw std::runtime_error(where(key) + ": " + zip_strerror(zip_));
    std::string s(static_cast<std::size_t>(st.size), '\0');
    const zip_int64_t got = s.empty() ? 0 : zip_fread(f, s.data(), s.size());
    const std::string why = zip_file_strerror(f);
    zip_fclose(f);
    if (got != static_cast<zip_int64_t>(s.size()))
      throw std::runtime_error(where(key) + ": truncated or damaged in the zip (" + why + ")");
    return s;
  }

  std::string where(const std::string& key) const { return "UMI store '" + path_ + "', " + key; }

 private:
  [[noreturn]] void too_big(const std::string& key, std::uint64_t size, std::uint64_t max) const {
    throw std::runtime_error(where(key) + ": " + std::to_string(size) +
                             " bytes, more than such an entry can hold (" + std::to_string(max) +
                             ")");
  }
  std::string path_;
  zip_t* zip_ = nullptr;
};

// ------------------------------------------------------------------ arrays

enum class Codec { none, blosc, zlib, jpegxl };

struct ZArray {
  std::string name;
  std::vector<std::uint64_t> shape, chunks;
  char kind = 'f';  // f, i, u
  int size = 4;     // bytes per element
  Codec codec = Codec::none;
  std::string sep = ".";
  double fill = 0.0;
  std::uint64_t chunk_elems() const {
    std::uint64_t n = 1;
    for (auto c : chunks) n *= c;
    return n;
  }
  std::uint64_t chunk_bytes() const { return chunk_elems() * static_cast<std::uint64_t>(size); }
};

constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;

ZArray open_array(const Store& s, const std::string& name) {
  const std::string key = name + "/.zarray";
  const auto text = s.get(key, 1 << 20);
  if (!text) throw std::runtime_error(s.where(name) + ": missing array (no " + key + ")");
  const auto j = nlohmann::json::parse(*text, nullptr, false);
  auto bad = [&](const std::string& what) -> std::runtime_error {
    return std::runtime_error(s.where(key) + ": " + what);
  };
  if (!j.is_object()) throw bad("not JSON");
  // A string member, or `fallback` when absent. (json's value() throws its
  // own type_error for a member of another type: found by fuzz_umi with a
  // compressor that was not an object.)
  auto text_member = [&](const nlohmann::json& o, const char* k, const std::string& fallback) {
    if (!o.contains(k)) return fallback;
    if (!o[k].is_string()) throw bad(std::string(k) + " is not a string");
    return o[k].get<std::string>();
  };
  if (!j.contains("zarr_format") || !j["zarr_format"].is_number_integer() ||
      j["zarr_format"].get<std::int64_t>() != 2)
    throw bad("zarr_format is not 2");
  ZArray a;
  a.name = name;
  for (const char* k : {"shape", "chunks"}) {
    if (!j.contains(k) || !j[k].is_array() || j[k].empty() || j[k].size() > 8)
      throw bad(std::string("no ") + k + " (a list of 1 to 8 sizes)");
    for (const auto& v : j[k]) {
      if (!v.is_number_unsigned()) throw bad(std::string(k) + " holds a non-integer");
      (std::string(k) == "shape" ? a.shape : a.chunks).push_back(v.get<std::uint64_t>());
    }
  }
  if (a.shape.size() != a.chunks.size()) throw bad("shape and chunks differ in length");
  for (std::size_t i = 0; i < a.shape.size(); ++i)
    if (a.chunks[i] == 0 || a.shape[i] > (1ull << 40))
      throw bad("a chunk of size 0 or a huge shape");
  const std::string dtype = text_member(j, "dtype", "");
  if (dtype.size() < 3 || (dtype[0] != '<' && dtype[0] != '|') ||
      std::string("fiu").find(dtype[1]) == std::string::npos)
    throw bad("dtype '" + dtype +
              "' is not supported; expected a little-endian float, int or uint (<f4, <f8, |u1, "
              "<i8, ...)");
  a.kind = dtype[1];
  a.size = std::atoi(dtype.c_str() + 2);
  if (!(a.size == 1 || a.size == 2 || a.size == 4 || a.size == 8) || (a.kind == 'f' && a.size < 4))
    throw bad("dtype '" + dtype + "' is not supported");
  if (text_member(j, "order", "C") != "C") throw bad("order is not C");
  if (j.contains("filters") && !j["filters"].is_null()) throw bad("filters are not supported");
  if (j.contains("dimension_separator") && j["dimension_separator"].is_string())
    a.sep = j["dimension_separator"].get<std::string>();
  if (a.sep != "." && a.sep != "/") throw bad("dimension_separator is neither '.' nor '/'");
  if (j.contains("fill_value") && j["fill_value"].is_number())
    a.fill = j["fill_value"].get<double>();
  if (!j.contains("compressor") || j["compressor"].is_null()) {
    a.codec = Codec::none;
  } else {
    if (!j["compressor"].is_object()) throw bad("compressor is neither null nor an object");
    const std::string id = text_member(j["compressor"], "id", "");
    if (id == "blosc")
      a.codec = Codec::blosc;
    else if (id == "zlib")
      a.codec = Codec::zlib;
    else if (id == "imagecodecs_jpegxl" || id == "jpegxl")
      a.codec = Codec::jpegxl;
    else
      throw bad("compressor '" + id +
                "' is not supported; supported: none, blosc, zlib, imagecodecs_jpegxl");
  }
  std::uint64_t n = a.size;
  for (auto c : a.chunks)
    if (__builtin_mul_overflow(n, c, &n) || n > kMaxChunkBytes) throw bad("chunks of over 1 GB");
  return a;
}

// One decoded JPEG-XL image of h x w RGB8 pixels.
void decode_jxl(const std::string& data, std::uint64_t h, std::uint64_t w, std::uint8_t* out,
                const std::string& where) {
  std::unique_ptr<JxlDecoder, void (*)(JxlDecoder*)> dec(JxlDecoderCreate(nullptr),
                                                         JxlDecoderDestroy);
  if (!dec) throw std::runtime_error(where + ": cannot create a JPEG-XL decoder");
  if (JxlDecoderSubscribeEvents(dec.get(), JXL_DEC_BASIC_INFO | JXL_DEC_FULL_IMAGE) !=
          JXL_DEC_SUCCESS ||
      JxlDecoderSetInput(dec.get(), reinterpret_cast<const std::uint8_t*>(data.data()),
                         data.size()) != JXL_DEC_SUCCESS)
    throw std::runtime_error(where + ": JPEG-XL decoder refused the input");
  JxlDecoderCloseInput(dec.get());
  const JxlPixelFormat fmt = {3, JXL_TYPE_UINT8, JXL_NATIVE_ENDIAN, 0};
  int frames = 0;
  for (;;) {
    const JxlDecoderStatus st = JxlDecoderProcessInput(dec.get());
    if (st == JXL_DEC_ERROR) throw std::runtime_error(where + ": not a valid JPEG-XL image");
    if (st == JXL_DEC_NEED_MORE_INPUT)
      throw std::runtime_error(where + ": the JPEG-XL image is truncated");
    if (st == JXL_DEC_BASIC_INFO) {
      JxlBasicInfo info;
      if (JxlDecoderGetBasicInfo(dec.get(), &info) != JXL_DEC_SUCCESS)
        throw std::runtime_error(where + ": no JPEG-XL header");
      if (info.xsize != w || info.ysize != h)
        throw std::runtime_error(where + ": a " + std::to_string(info.xsize) + "x" +
                                 std::to_string(info.ysize) + " image in a chunk of " +
                                 std::to_string(w) + "x" + std::to_string(h));
    } else if (st == JXL_DEC_NEED_IMAGE_OUT_BUFFER) {
      std::size_t n = 0;
      if (JxlDecoderImageOutBufferSize(dec.get(), &fmt, &n) != JXL_DEC_SUCCESS || n != h * w * 3)
        throw std::runtime_error(where + ": unexpected JPEG-XL image size");
      if (JxlDecoderSetImageOutBuffer(dec.get(), &fmt, out, n) != JXL_DEC_SUCCESS)
        throw std::runtime_error(where + ": JPEG-XL decoder refused the buffer");
    } else if (st == JXL_DEC_FULL_IMAGE) {
      if (++frames > 1) throw std::runtime_error(where + ": more than one image in the chunk");
    } else if (st == JXL_DEC_SUCCESS) {
      break;
    }
  }
  if (frames != 1) throw std::runtime_error(where + ": no image decoded");
}

// The decoded bytes of the chunk at `idx` (fill values where the store has none).
std::vector<std::uint8_t> read_chunk(const Store& s, const ZArray& a,
                                     const std::vector<std::uint64_t>& idx) {
  std::string key = a.name + "/";
  for (std::size_t i = 0; i < idx.size(); ++i) key += (i ? a.sep : "") + std::to_string(idx[i]);
  const std::uint64_t nbytes = a.chunk_bytes();
  std::vector<std::uint8_t> out(static_cast<std::size_t>(nbytes));
  // A compressed chunk is at most its raw size plus the codec's overhead.
  const auto raw = s.get(key, nbytes + (1 << 16));
  if (!raw) {
    // zarr: a chunk never written holds the fill value
    for (std::uint64_t i = 0; i < a.chunk_elems(); ++i) {
      std::uint8_t* p = &out[static_cast<std::size_t>(i * a.size)];
      if (a.kind == 'f' && a.size == 4) {
        const float v = static_cast<float>(a.fill);
        std::memcpy(p, &v, 4);
      } else if (a.kind == 'f') {
        std::memcpy(p, &a.fill, 8);
      } else {
        const auto v = static_cast<std::int64_t>(a.fill);
        std::memcpy(p, &v, static_cast<std::size_t>(a.size));
      }
    }
    return out;
  }
  const std::string where = s.where(key);
  switch (a.codec) {
    case Codec::none:
      if (raw->size() != nbytes)
        throw std::runtime_error(where + ": " + std::to_string(raw->size()) + " bytes, expected " +
                                 std::to_string(nbytes) + " (an uncompressed chunk)");
      std::memcpy(out.data(), raw->data(), out.size());
      break;
    case Codec::blosc: {
      std::size_t dest = 0;
      if (raw->size() < BLOSC_MIN_HEADER_LENGTH ||
          blosc_cbuffer_validate(raw->data(), raw->size(), &dest) != 0 || dest != nbytes)
        throw std::runtime_error(where + ": not a Blosc chunk of " + std::to_string(nbytes) +
                                 " bytes (corrupt)");
      if (blosc_decompress_ctx(raw->data(), out.data(), out.size(), 1) != static_cast<int>(nbytes))
        throw std::runtime_error(where + ": Blosc could not decompress it (corrupt)");
      break;
    }
    case Codec::zlib: {
      uLongf dest = static_cast<uLongf>(nbytes);
      if (uncompress(out.data(), &dest, reinterpret_cast<const Bytef*>(raw->data()),
                     static_cast<uLong>(raw->size())) != Z_OK ||
          dest != nbytes)
        throw std::runtime_error(where + ": zlib could not decompress it (corrupt)");
      break;
    }
    case Codec::jpegxl:
      if (a.shape.size() != 4 || a.chunks[0] != 1 || a.chunks[3] != 3 || a.size != 1)
        throw std::runtime_error(where +
                                 ": JPEG-XL chunks must be single uint8 images [1, H, W, 3]");
      decode_jxl(*raw, a.chunks[1], a.chunks[2], out.data(), where);
      break;
  }
  return out;
}

double element(const std::uint8_t* p, char kind, int size) {
  switch (kind) {
    case 'f':
      if (size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'i': {
      std::int64_t v = 0;
      std::memcpy(&v, p, static_cast<std::size_t>(size));
      if (size < 8 && (p[size - 1] & 0x80)) v |= ~((std::int64_t{1} << (8 * size)) - 1);
      return static_cast<double>(v);
    }
    default: {
      std::uint64_t v = 0;
      std::memcpy(&v, p, static_cast<std::size_t>(size));
      return static_cast<double>(v);
    }
  }
}

// A 1-D or 2-D numeric array, whole, as doubles (row-major).
std::vector<double> read_numeric(const Store& s, const ZArray& a) {
  if (a.shape.size() > 2 || a.codec == Codec::jpegxl)
    throw std::runtime_error(s.where(a.name) + ": expected a 1-D or 2-D numeric array");
  const std::uint64_t rows = a.shape[0], cols = a.shape.size() == 2 ? a.shape[1] : 1;
  const std::uint64_t crow = a.chunks[0], ccol = a.shape.size() == 2 ? a.chunks[1] : 1;
  std::vector<double> out(static_cast<std::size_t>(rows * cols));
  for (std::uint64_t r0 = 0; r0 < rows; r0 += crow)
    for (std::uint64_t c0 = 0; c0 < cols; c0 += ccol) {
      std::vector<std::uint64_t> idx{r0 / crow};
      if (a.shape.size() == 2) idx.push_back(c0 / ccol);
      const auto chunk = read_chunk(s, a, idx);
      for (std::uint64_t r = r0; r < std::min(rows, r0 + crow); ++r)
        for (std::uint64_t c = c0; c < std::min(cols, c0 + ccol); ++c)
          out[static_cast<std::size_t>(r * cols + c)] =
              element(&chunk[static_cast<std::size_t>(((r - r0) * ccol + (c - c0)) * a.size)],
                      a.kind, a.size);
    }
  return out;
}

// Frames of an image array, one chunk decoded at a time.
class Frames {
 public:
  Frames(const Store& s, ZArray a) : s_(s), a_(std::move(a)) {
    if (a_.shape.size() != 4 || a_.shape[3] != 3 || a_.kind != 'u' || a_.size != 1)
      throw std::runtime_error(s_.where(a_.name) + ": expected uint8 images [N, H, W, 3]");
    if (a_.chunks[1] != a_.shape[1] || a_.chunks[2] != a_.shape[2] || a_.chunks[3] != 3)
      throw std::runtime_error(s_.where(a_.name) +
                               ": expected chunks of whole images [n, H, W, 3]");
    if (a_.shape[1] < 1 || a_.shape[2] < 1 || a_.shape[1] > 16384 || a_.shape[2] > 16384)
      throw std::runtime_error(s_.where(a_.name) + ": an image size of " +
                               std::to_string(a_.shape[2]) + "x" + std::to_string(a_.shape[1]));
  }
  int height() const { return static_cast<int>(a_.shape[1]); }
  int width() const { return static_cast<int>(a_.shape[2]); }
  const std::uint8_t* frame(std::uint64_t i) {
    const std::uint64_t c = i / a_.chunks[0];
    if (!have_ || c != chunk_index_) {
      chunk_ = read_chunk(s_, a_, {c, 0, 0, 0});
      chunk_index_ = c;
      have_ = true;
    }
    return &chunk_[static_cast<std::size_t>((i - c * a_.chunks[0]) * a_.shape[1] * a_.shape[2] *
                                            3)];
  }

 private:
  const Store& s_;
  ZArray a_;
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_index_ = 0;
  bool have_ = false;
};

// Per output index, the source indices it covers and their weights (sum 1).
std::vector<std::vector<std::pair<int, double>>> area_weights(int in, int out) {
  std::vector<std::vector<std::pair<int, double>>> w(static_cast<std::size_t>(out));
  const double scale = static_cast<double>(in) / out;
  for (int o = 0; o < out; ++o) {
    const double a = o * scale, b = (o + 1) * scale;
    for (int i = static_cast<int>(std::floor(a)); i < std::min(in, static_cast<int>(std::ceil(b)));
         ++i) {
      const double overlap = std::min<double>(b, i + 1) - std::max<double>(a, i);
      if (overlap > 1e-12) w[static_cast<std::size_t>(o)].emplace_back(i, overlap / scale);
    }
  }
  return w;
}

}  // namespace

std::vector<std::uint8_t> resize_area(const std::uint8_t* src, int h, int w, int out_h, int out_w) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(out_h) * out_w * 3);
  if (h == out_h && w == out_w) {
    std::memcpy(out.data(), src, out.size());
    return out;
  }
  const auto wy = area_weights(h, out_h), wx = area_weights(w, out_w);
  std::vector<double> rows(static_cast<std::size_t>(h) * out_w * 3);  // horizontal pass
  for (int y = 0; y < h; ++y)
    for (int ox = 0; ox < out_w; ++ox)
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (const auto& [x, k] : wx[static_cast<std::size_t>(ox)])
          v += k * src[(static_cast<std::size_t>(y) * w + x) * 3 + c];
        rows[(static_cast<std::size_t>(y) * out_w + ox) * 3 + c] = v;
      }
  for (int oy = 0; oy < out_h; ++oy)
    for (int ox = 0; ox < out_w; ++ox)
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (const auto& [y, k] : wy[static_cast<std::size_t>(oy)])
          v += k * rows[(static_cast<std::size_t>(y) * out_w + ox) * 3 + c];
        out[(static_cast<std::size_t>(oy) * out_w + ox) * 3 + c] =
            static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
  return out;
}

DatasetInfo read_umi_store(const std::string& path, const UmiImportOptions& opts,
                           const std::function<void(Demo&&)>& sink) {
  if (opts.every < 1 || !(opts.source_rate_hz > 0) || opts.height < 1 || opts.width < 1 ||
      opts.height > 4096 || opts.width > 4096)
    throw std::invalid_argument("UMI import: every >= 1, a positive rate, image sizes 1..4096");
  const Store s(path);
  const ZArray ends_a = open_array(s, "meta/episode_ends");
  const std::vector<double> ends = read_numeric(s, ends_a);
  const ZArray pos_a = open_array(s, "data/robot0_eef_pos");
  const ZArray rot_a = open_array(s, "data/robot0_eef_rot_axis_angle");
  const ZArray grip_a = open_array(s, "data/robot0_gripper_width");
  Frames frames(s, open_array(s, "data/" + opts.camera));
  auto need_cols = [&](const ZArray& a, std::uint64_t cols) {
    if (a.shape.size() != 2 || a.shape[1] != cols)
      throw std::runtime_error(s.where(a.name) + ": expected [N, " + std::to_string(cols) + "]");
  };
  need_cols(pos_a, 3);
  need_cols(rot_a, 3);
  need_cols(grip_a, 1);
  const std::uint64_t n = pos_a.shape[0];
  for (const ZArray* a : {&rot_a, &grip_a})
    if (a->shape[0] != n)
      throw std::runtime_error(s.where(a->name) + ": " + std::to_string(a->shape[0]) +
                               " samples, but data/robot0_eef_pos has " + std::to_string(n));
  {
    const ZArray cam = open_array(s, "data/" + opts.camera);
    if (cam.shape[0] != n)
      throw std::runtime_error(s.where(cam.name) + ": " + std::to_string(cam.shape[0]) +
                               " samples, but data/robot0_eef_pos has " + std::to_string(n));
  }
  double prev = 0;
  for (std::size_t e = 0; e < ends.size(); ++e) {
    if (!(ends[e] > prev) || ends[e] != std::floor(ends[e]))
      throw std::runtime_error(s.where("meta/episode_ends") + ": entry " + std::to_string(e) +
                               " (" + std::to_string(ends[e]) +
                               ") does not increase (an episode of no samples)");
    prev = ends[e];
  }
  if (ends.empty() || ends.back() != static_cast<double>(n))
    throw std::runtime_error(s.where("meta/episode_ends") + ": the episodes end at " +
                             (ends.empty() ? std::string("nothing")
                                           : std::to_string(static_cast<long long>(ends.back()))) +
                             " but the arrays hold " + std::to_string(n) + " samples");
  const std::vector<double> pos = read_numeric(s, pos_a), rot = read_numeric(s, rot_a),
                            grip = read_numeric(s, grip_a);
  DatasetInfo info;
  info.env = "UMI replay buffer " + fs::path(path).filename().string();
  info.obs_rate_hz = info.action_rate_hz = opts.source_rate_hz / opts.every;
  std::uint64_t begin = 0;
  const std::size_t episodes =
      opts.max_episodes > 0
          ? std::min<std::size_t>(ends.size(), static_cast<std::size_t>(opts.max_episodes))
          : ends.size();
  for (std::size_t e = 0; e < episodes; ++e) {
    const auto end = static_cast<std::uint64_t>(ends[e]);
    Demo d;
    d.seed = e;
    d.success = true;  // UMI's released demonstrations are the successful ones
    d.height = opts.height;
    d.width = opts.width;
    for (std::uint64_t i = begin; i < end; i += static_cast<std::uint64_t>(opts.every)) {
      const std::string at = s.where("sample " + std::to_string(i));
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(pos[i * 3 + k]) || !std::isfinite(rot[i * 3 + k]) ||
            !std::isfinite(grip[i]))
          throw std::runtime_error(at + " (episode " + std::to_string(e) +
                                   "): a non-finite pose or gripper width");
      const Eigen::Vector3d w(rot[i * 3], rot[i * 3 + 1], rot[i * 3 + 2]);
      if (w.norm() > 1e3) throw std::runtime_error(at + ": not a rotation vector");
      const auto r6 = math::rotation_to_rot6d(math::so3_exp(w));
      for (int k = 0; k < 3; ++k) d.eef_pos.push_back(static_cast<float>(pos[i * 3 + k]));
      for (int k = 0; k < 6; ++k) d.eef_rot6d.push_back(static_cast<float>(r6(k)));
      d.gripper_width.push_back(static_cast<float>(grip[i]));
      d.timestamp.push_back(static_cast<double>(i - begin) / opts.source_rate_hz);
      // UMI's action at a sample is the EE pose and width there.
      for (int k = 0; k < 3; ++k) d.actions.push_back(static_cast<float>(pos[i * 3 + k]));
      for (int k = 0; k < 6; ++k) d.actions.push_back(static_cast<float>(r6(k)));
      d.actions.push_back(static_cast<float>(grip[i]));
      const auto img =
          resize_area(frames.frame(i), frames.height(), frames.width(), opts.height, opts.width);
      d.rgb.insert(d.rgb.end(), img.begin(), img.end());
    }
    begin = end;
    sink(std::move(d));
  }
  return info;
}

std::size_t import_umi(const std::string& store, const std::string& out,
                       const UmiImportOptions& opts) {
  if (fs::exists(out))
    throw std::runtime_error("'" + out + "' exists: the import writes a new dataset");
  const std::string tmp = out + ".importing";
  std::error_code ec;
  fs::remove(tmp, ec);
  fs::remove(tmp + ".undo", ec);
  std::size_t count = 0;
  try {
    DatasetInfo info;
    info.obs_rate_hz = info.action_rate_hz = opts.source_rate_hz / opts.every;
    info.env = "UMI replay buffer " + fs::path(store).filename().string();
    read_umi_store(store, opts, [&](Demo&& d) {
      append_demo(tmp, d, info);
      ++count;
    });
    if (count == 0) throw std::runtime_error("UMI store '" + store + "' holds no episodes");
    fs::rename(tmp, out);
  } catch (...) {
    fs::remove(tmp, ec);
    fs::remove(tmp + ".undo", ec);
    throw;
  }
  return count;
}

}  // namespace amflow::policy
