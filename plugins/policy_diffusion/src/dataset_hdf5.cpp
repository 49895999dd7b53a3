#include <H5Cpp.h>

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "amflow/policy/dataset.hpp"
#include "hdf5_undo.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#include <sanitizer/common_interface_defs.h>
#define AMFLOW_ASAN_BUILD 1
#endif
#endif

namespace amflow::policy {
namespace {

constexpr const char* kFormat = "amflow.demos";
constexpr int kFormatVersion = 1;
constexpr const char* kFrames =
    "world: z-up ENU, m; ee: gripper centre, x along the stick, z up; rot6d = first two columns "
    "of world_R_ee (r11 r21 r31 r12 r22 r32); images RGB8 top row first";
constexpr const char* kActionLayout = "pos_x pos_y pos_z rot6d_0..5 gripper_width (world frame)";

bool exists(const H5::Group& g, const std::string& name) {
  return H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0;
}

template <class T>
void write_scalar_attr(H5::H5Object& o, const std::string& name, const H5::PredType& type, T v) {
  if (o.attrExists(name)) o.removeAttr(name);
  o.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, &v);
}

void write_string_attr(H5::H5Object& o, const std::string& name, const std::string& v) {
  if (o.attrExists(name)) o.removeAttr(name);
  const H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  o.createAttribute(name, t, H5::DataSpace(H5S_SCALAR)).write(t, v);
}

double read_double_attr(const H5::H5Object& o, const std::string& name) {
  double v = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_DOUBLE, &v);
  return v;
}

std::int64_t read_int_attr(const H5::H5Object& o, const std::string& name) {
  std::int64_t v = 0;
  o.openAttribute(name).read(H5::PredType::NATIVE_INT64, &v);
  return v;
}

std::string read_string_attr(const H5::H5Object& o, const std::string& name) {
  const H5::Attribute a = o.openAttribute(name);
  std::string v;
  a.read(a.getStrType(), v);
  return v;
}

template <class T>
void write_array(H5::Group& g, const std::string& name, const H5::PredType& type,
                 const std::vector<T>& v, std::vector<hsize_t> dims, bool compress = false) {
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  H5::DSetCreatPropList plist;
  if (compress && dims[0] > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;  // one frame per chunk: a training batch reads scattered frames
    plist.setChunk(static_cast<int>(chunk.size()), chunk.data());
    plist.setDeflate(4);
  }
  g.createDataSet(name, type, space, plist).write(v.data(), type);
}

// The most bytes a dataset of a file of `file_bytes` can really hold:
// amflow compresses with deflate only, whose ratio is at most 1032:1 (plus a
// MiB of slack for tiny files). A larger extent is the file's claim, not its
// data (an unwritten, fill-valued dataset; or a corrupt header).
std::size_t max_dataset_bytes(std::uintmax_t file_bytes) {
  constexpr std::uintmax_t kDeflateMaxRatio = 1032;
  return static_cast<std::size_t>(std::min<std::uintmax_t>(file_bytes, std::uintmax_t{1} << 40) *
                                      kDeflateMaxRatio +
                                  (1u << 20));
}

// How much of the file a read touches: everything, or (the check of a
// large file in a child process) every object, attribute and extent but
// not the arrays' elements.
enum class Depth { full, metadata };

template <class T>
std::vector<T> read_array(const H5::Group& g, const std::string& name, const H5::PredType& type,
                          const std::vector<hsize_t>& expect, const std::string& where,
                          std::size_t max_bytes, Depth depth) {
  if (!exists(g, name)) throw std::runtime_error("missing dataset " + where + "/" + name);
  const H5::DataSet ds = g.openDataSet(name);
  const H5::DataSpace sp = ds.getSpace();
  const int nd = sp.getSimpleExtentNdims();
  std::vector<hsize_t> dims(static_cast<std::size_t>(nd));
  sp.getSimpleExtentDims(dims.data());
  bool ok = dims.size() == expect.size();
  for (std::size_t i = 0; ok && i < dims.size(); ++i) ok = expect[i] == 0 || dims[i] == expect[i];
  auto str = [](const std::vector<hsize_t>& d) {
    std::string s = "[";
    for (std::size_t i = 0; i < d.size(); ++i)
      s += (i ? ", " : "") + (d[i] == 0 ? std::string("*") : std::to_string(d[i]));
    return s + "]";
  };
  if (!ok) {
    throw std::runtime_error("dataset " + where + "/" + name + " has shape " + str(dims) +
                             ", expected " + str(expect));
  }
  // The extents are the file's claim: a few-KB file can declare a dataset
  // of 2^40 elements (no storage, fill value), and the product can wrap
  // around, so that ds.read would write past a too-small vector. Checked
  // before allocating (a crafted file; fuzz/regressions/fuzz_demos).
  std::size_t n = 1;
  for (hsize_t d : dims)
    if (__builtin_mul_overflow(n, static_cast<std::size_t>(d), &n) || n > max_bytes / sizeof(T))
      throw std::runtime_error("dataset " + where + "/" + name + " declares " + str(dims) +
                               " elements, more than the file can hold (" +
                               std::to_string(max_bytes) + " bytes at deflate's best ratio)");
  if (depth == Depth::metadata) {
    (void)ds.getDataType();  // the type message is decoded, as a read would
    return {};
  }
  std::vector<T> v(n);
  if (n) ds.read(v.data(), type);
  return v;
}

}  // namespace

void Demo::check() const {
  const std::size_t T = size();
  auto need = [&](std::size_t got, std::size_t want, const char* what) {
    if (got != want)
      throw std::invalid_argument(std::string("demo: ") + what + " has " + std::to_string(got) +
                                  " values, expected " + std::to_string(want) + " for " +
                                  std::to_string(T) + " samples");
  };
  if (height <= 0 || width <= 0) throw std::invalid_argument("demo: image size not set");
  need(rgb.size(), T * static_cast<std::size_t>(height * width * 3), "camera0_rgb");
  need(eef_pos.size(), 3 * T, "eef_pos");
  need(eef_rot6d.size(), 6 * T, "eef_rot6d");
  need(timestamp.size(), T, "timestamp");
  need(actions.size(), kActionDim * T, "actions");
}

namespace {

void sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("cannot sync '" + path + "': " + why);
  }
  ::close(fd);
}

// Writes the next demo into the open file; returns its group's name.
std::string write_demo(H5::H5File& file, const Demo& demo, const DatasetInfo& info) {
  H5::Group data = exists(file, "data") ? file.openGroup("data") : file.createGroup("data");
  std::int64_t n = 0, total = 0;
  if (data.attrExists("num_demos")) {
    n = read_int_attr(data, "num_demos");
    total = read_int_attr(data, "total");
    for (const char* key : {"obs_rate_hz", "action_rate_hz"}) {
      const double file_rate = read_double_attr(data, key);
      const double mine =
          std::string(key) == "obs_rate_hz" ? info.obs_rate_hz : info.action_rate_hz;
      if (std::abs(file_rate - mine) > 1e-9)
        throw std::runtime_error("/data attribute " + std::string(key) + " is " +
                                 std::to_string(file_rate) + " Hz but this demo's is " +
                                 std::to_string(mine) + " Hz");
    }
  } else {
    write_string_attr(data, "format", kFormat);
    write_scalar_attr(data, "format_version", H5::PredType::NATIVE_INT64,
                      static_cast<std::int64_t>(kFormatVersion));
    write_string_attr(data, "env", info.env);
    write_scalar_attr(data, "obs_rate_hz", H5::PredType::NATIVE_DOUBLE, info.obs_rate_hz);
    write_scalar_attr(data, "action_rate_hz", H5::PredType::NATIVE_DOUBLE, info.action_rate_hz);
    write_string_attr(data, "frames", kFrames);
    write_string_attr(data, "action_layout", kActionLayout);
  }
  const std::string name = "demo_" + std::to_string(n);
  H5::Group g = data.createGroup(name);
  H5::Group obs = g.createGroup("obs");
  const auto T = static_cast<hsize_t>(demo.size());
  write_array(obs, "camera0_rgb", H5::PredType::NATIVE_UINT8, demo.rgb,
              {T, static_cast<hsize_t>(demo.height), static_cast<hsize_t>(demo.width), 3}, true);
  write_array(obs, "eef_pos", H5::PredType::NATIVE_FLOAT, demo.eef_pos, {T, 3});
  write_array(obs, "eef_rot6d", H5::PredType::NATIVE_FLOAT, demo.eef_rot6d, {T, 6});
  write_array(obs, "gripper_width", H5::PredType::NATIVE_FLOAT, demo.gripper_width, {T, 1});
  write_array(obs, "timestamp", H5::PredType::NATIVE_DOUBLE, demo.timestamp, {T});
  write_array(g, "actions", H5::PredType::NATIVE_FLOAT, demo.actions, {T, kActionDim});
  write_scalar_attr(g, "num_samples", H5::PredType::NATIVE_INT64, static_cast<std::int64_t>(T));
  write_scalar_attr(g, "seed", H5::PredType::NATIVE_UINT64, demo.seed);
  write_scalar_attr(g, "success", H5::PredType::NATIVE_INT64,
                    static_cast<std::int64_t>(demo.success ? 1 : 0));
  {
    const hsize_t three = 3;
    if (g.attrExists("hole_center")) g.removeAttr("hole_center");
    g.createAttribute("hole_center", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &three))
        .write(H5::PredType::NATIVE_DOUBLE, demo.hole_center);
  }
  write_scalar_attr(data, "num_demos", H5::PredType::NATIVE_INT64, n + 1);
  write_scalar_attr(data, "total", H5::PredType::NATIVE_INT64,
                    total + static_cast<std::int64_t>(T));
  return name;
}

}  // namespace

// Crash safety (a collection killed at any moment keeps every demo saved
// before): a new file is written under a private name and renamed into
// place; an existing one is appended to through the undo-journal driver
// (hdf5_undo.hpp), so that an append killed half-way is rolled back by the
// next open.
std::string append_demo(const std::string& path, const Demo& demo, const DatasetInfo& info) {
  demo.check();
  H5::Exception::dontPrint();
  const bool fresh = !std::filesystem::exists(path);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  if (!fresh) {
    try {
      detail::roll_back_interrupted_append(path);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("dataset '" + path + "': " + e.what());
    }
  }
  detail::take_driver_error();  // an earlier call's
  auto fail = [&](const std::string& why) {
    std::string msg = "dataset '" + path + "': " + why;
    const std::string driver = detail::take_driver_error();
    if (!driver.empty() && msg.find(driver) == std::string::npos) msg += " (" + driver + ")";
    std::error_code ec;
    try {
      if (fresh)
        std::filesystem::remove(tmp, ec);
      else
        detail::roll_back_interrupted_append(path);  // the file as it was before
    } catch (const std::exception& e) {
      msg += "; and the rollback failed: " + std::string(e.what());
    }
    return std::runtime_error(msg);
  };
  try {
    if (fresh) {
      // A new dataset may name a folder that does not exist yet (data/ in a fresh clone).
      const std::filesystem::path parent = std::filesystem::path(path).parent_path();
      std::error_code ec;
      if (!parent.empty()) std::filesystem::create_directories(parent, ec);
      if (ec)
        throw std::runtime_error("cannot create the folder '" + parent.string() +
                                 "': " + ec.message());
    }
    std::string name;
    {
      H5::FileAccPropList fapl = H5::FileAccPropList::DEFAULT;
      if (!fresh) {
        const hid_t undo = detail::undo_fapl();
        fapl = H5::FileAccPropList(undo);  // a copy
        H5Pclose(undo);
      }
      H5::H5File file(fresh ? tmp : path, fresh ? H5F_ACC_TRUNC : H5F_ACC_RDWR,
                      H5::FileCreatPropList::DEFAULT, fapl);
      name = write_demo(file, demo, info);  // its groups are closed when it returns
      if (!fresh) detail::arm_commit(path);
      file.close();
    }
    if (fresh) {
      sync_file(tmp);
      std::filesystem::rename(tmp, path);
      const std::string dir = std::filesystem::path(path).parent_path().string();
      sync_file(dir.empty() ? "." : dir);
    } else if (std::filesystem::exists(detail::undo_journal_path(path))) {
      throw std::runtime_error("the append did not commit (its undo journal is still there)");
    }
    return name;
  } catch (const H5::Exception& e) {
    throw fail("HDF5 error in " + e.getFuncName() + ": " + e.getDetailMsg());
  } catch (const std::filesystem::filesystem_error& e) {
    throw fail(e.what());
  } catch (const std::runtime_error& e) {
    throw fail(e.what());
  }
}

namespace {

std::vector<Demo> read_demos_in_process(const std::string& path, DatasetInfo* info, Depth depth) {
  H5::Exception::dontPrint();
  try {
    const std::size_t cap = max_dataset_bytes(std::filesystem::file_size(path));
    const H5::H5File file(path, H5F_ACC_RDONLY);
    if (!exists(file, "data")) throw std::runtime_error("no /data group (not an amflow dataset)");
    const H5::Group data = file.openGroup("data");
    if (!data.attrExists("format") || read_string_attr(data, "format") != kFormat)
      throw std::runtime_error("/data has no attribute format = '" + std::string(kFormat) + "'");
    if (info) {
      info->env = read_string_attr(data, "env");
      info->obs_rate_hz = read_double_attr(data, "obs_rate_hz");
      info->action_rate_hz = read_double_attr(data, "action_rate_hz");
    }
    const std::int64_t n = read_int_attr(data, "num_demos");
    // reserve() of a negative or huge count threw std::length_error (not
    // the documented runtime_error): a count beyond /data's members is an error.
    const hsize_t members = data.getNumObjs();
    if (n < 0 || static_cast<hsize_t>(n) > members)
      throw std::runtime_error("/data has num_demos = " + std::to_string(n) + " but " +
                               std::to_string(members) + " members");
    std::vector<Demo> demos;
    demos.reserve(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i) {
      const std::string where = "/data/demo_" + std::to_string(i);
      if (!exists(data, "demo_" + std::to_string(i)))
        throw std::runtime_error("missing group " + where);
      const H5::Group g = data.openGroup("demo_" + std::to_string(i));
      if (!exists(g, "obs")) throw std::runtime_error("missing group " + where + "/obs");
      const H5::Group obs = g.openGroup("obs");
      Demo d;
      d.gripper_width = read_array<float>(obs, "gripper_width", H5::PredType::NATIVE_FLOAT, {0, 1},
                                          where + "/obs", cap, depth);
      const auto T = static_cast<hsize_t>(d.gripper_width.size());
      {
        if (!exists(obs, "camera0_rgb"))
          throw std::runtime_error("missing dataset " + where + "/obs/camera0_rgb");
        hsize_t dims[4] = {0, 0, 0, 0};
        const H5::DataSpace sp = obs.openDataSet("camera0_rgb").getSpace();
        if (sp.getSimpleExtentNdims() != 4)
          throw std::runtime_error("dataset " + where + "/obs/camera0_rgb is not [T, H, W, 3]");
        sp.getSimpleExtentDims(dims);
        // An int image size: larger extents would wrap (to 0 or below).
        if (dims[1] < 1 || dims[2] < 1 || dims[1] > 65535 || dims[2] > 65535)
          throw std::runtime_error("dataset " + where + "/obs/camera0_rgb has an image size of " +
                                   std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                                   "; expected 1 to 65535 pixels each way");
        d.height = static_cast<int>(dims[1]);
        d.width = static_cast<int>(dims[2]);
        d.rgb = read_array<std::uint8_t>(obs, "camera0_rgb", H5::PredType::NATIVE_UINT8,
                                         {T, dims[1], dims[2], 3}, where + "/obs", cap, depth);
      }
      d.eef_pos = read_array<float>(obs, "eef_pos", H5::PredType::NATIVE_FLOAT, {T, 3},
                                    where + "/obs", cap, depth);
      d.eef_rot6d = read_array<float>(obs, "eef_rot6d", H5::PredType::NATIVE_FLOAT, {T, 6},
                                      where + "/obs", cap, depth);
      d.timestamp = read_array<double>(obs, "timestamp", H5::PredType::NATIVE_DOUBLE, {T},
                                       where + "/obs", cap, depth);
      d.actions = read_array<float>(g, "actions", H5::PredType::NATIVE_FLOAT,
                                    {T, static_cast<hsize_t>(kActionDim)}, where, cap, depth);
      if (g.attrExists("seed")) {
        std::uint64_t s = 0;
        g.openAttribute("seed").read(H5::PredType::NATIVE_UINT64, &s);
        d.seed = s;
      }
      if (g.attrExists("success")) d.success = read_int_attr(g, "success") != 0;
      if (g.attrExists("hole_center"))
        g.openAttribute("hole_center").read(H5::PredType::NATIVE_DOUBLE, d.hole_center);
      if (depth == Depth::full) demos.push_back(std::move(d));
    }
    return demos;
  } catch (const H5::Exception& e) {
    throw std::runtime_error("dataset '" + path + "': HDF5 error in " + e.getFuncName() + ": " +
                             e.getDetailMsg());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("dataset '" + path + "': " + e.what());
  }
}

// libhdf5 1.10 trusts the sizes and addresses in a file's metadata: two
// corrupt files found by fuzz_demos make it read 16 MB past a heap buffer
// (a global-heap object's size field, in a string attribute) and use freed
// memory (an attribute message), crashing the process or worse
// (fuzz/regressions/fuzz_demos, docs/reliability.md). So a file is first read
// in a child process, whose crash is an error here, then read again here:
// completely in the child for files up to kChildReadsAll bytes, its
// metadata (every object, attribute and extent) for larger ones. The same
// code runs in both processes on the same bytes, so a file the child read
// cleanly does not crash the second read.
constexpr std::uintmax_t kChildReadsAll = 64ull << 20;
constexpr int kChildTimeoutMs = 60'000;

std::string signal_name(int sig) {
  const char* d = strsignal(sig);
  return std::to_string(sig) + " (" + (d ? d : "unknown") + ")";
}

void check_in_child(const std::string& path, Depth depth) {
  int fds[2];
  if (pipe(fds) != 0) return;  // no check possible: read in process as before
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return;
  }
  if (pid == 0) {
    close(fds[0]);
    // Freed memory filled with a pattern, so that a use after free inside
    // libhdf5 reads garbage and fails here rather than passing silently.
    mallopt(M_PERTURB, 0xa5);
#ifdef AMFLOW_ASAN_BUILD
    // The fuzz build: an ASan report here ends this child only; libFuzzer's
    // death callback would save the input as a crash of the fuzzer.
    __sanitizer_set_death_callback(nullptr);
#endif
    int status = 0;
    std::string msg;
    try {
      DatasetInfo scratch;  // the attributes the parent may read, read here too
      read_demos_in_process(path, &scratch, depth);
    } catch (const std::exception& e) {
      msg = e.what();
      status = 3;
    } catch (...) {
      status = 4;
    }
    for (std::size_t off = 0; off < msg.size();) {
      const ssize_t w = write(fds[1], msg.data() + off, msg.size() - off);
      if (w <= 0) break;
      off += static_cast<std::size_t>(w);
    }
    _exit(status);  // no atexit handlers, no flush of the parent's buffers
  }
  close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kChildTimeoutMs);
  bool timed_out = false;
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(left));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      timed_out = r == 0;
      break;
    }
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the child closed the pipe: it has ended
  }
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  const std::string what = depth == Depth::full ? "reading the file" : "reading the file's metadata";
  if (timed_out)
    throw std::runtime_error("dataset '" + path + "': libhdf5 did not finish " + what + " in " +
                             std::to_string(kChildTimeoutMs / 1000) +
                             " s (a corrupt file; the reading process was killed)");
  if (WIFSIGNALED(st))
    throw std::runtime_error("dataset '" + path + "': libhdf5 crashed with signal " +
                             signal_name(WTERMSIG(st)) + " " + what +
                             ": the file is corrupt (libhdf5 1.10 does not check a file's "
                             "metadata; see docs/reliability.md)");
  if (WIFEXITED(st) && WEXITSTATUS(st) != 0 && WEXITSTATUS(st) != 3)
    throw std::runtime_error("dataset '" + path + "': the process " + what +
                             " failed with exit status " + std::to_string(WEXITSTATUS(st)) +
                             ": the file is corrupt (libhdf5 1.10 does not check a file's "
                             "metadata; see docs/reliability.md)");
  // 0 (read) or 3 (a clean error): the same read here gives the same
  // result, and its error message.
}

}  // namespace

std::vector<Demo> read_demos(const std::string& path, DatasetInfo* info) {
  if (!std::filesystem::exists(path))
    throw std::runtime_error("dataset '" + path + "' does not exist");
  // An append killed half-way left its undo journal: the file goes back to
  // what it was before that append (hdf5_undo.hpp).
  try {
    detail::roll_back_interrupted_append(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("dataset '" + path + "': " + e.what());
  }
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  check_in_child(path, !ec && bytes <= kChildReadsAll ? Depth::full : Depth::metadata);
  return read_demos_in_process(path, info, Depth::full);
}

}  // namespace amflow::policy
