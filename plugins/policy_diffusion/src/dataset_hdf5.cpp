#include <H5Cpp.h>
#include <fcntl.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "amflow/internal/child_process.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/policy/dataset.hpp"
#include "hdf5_undo.hpp"

namespace amflow::policy {
namespace {

constexpr const char* kFormat = "amflow.demos";
// 1: eef_pos, eef_rot6d, gripper_width, actions [T, 10] with amflow's rot6d.
// 2: robomimic's and UMI's names and an axis-angle rotation everywhere, so
//    that other tools read the file without knowing amflow's rot6d.
constexpr int kFormatVersion = 2;
constexpr const char* kFrames =
    "world: z-up ENU, m; ee: gripper centre, x along the stick, z up; rotations as the rotation "
    "vector (axis * angle, rad) of world_R_ee; images RGB8 top row first";
constexpr const char* kActionLayout =
    "pos_x pos_y pos_z rot_x rot_y rot_z gripper_width: the commanded world_T_ee (absolute; "
    "rotation vector, rad) and width (m)";
constexpr double kRotTolerance = 1e-3;  // float data: |a|, |b| = 1 and a.b = 0 within this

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

// How far a 6D vector (amflow's rot6d: R's first two columns) is from one.
double rot6d_error(const float* r) {
  const Eigen::Vector3d a(r[0], r[1], r[2]), b(r[3], r[4], r[5]);
  return std::max({std::abs(a.norm() - 1), std::abs(b.norm() - 1), std::abs(a.dot(b))});
}

Eigen::Vector3d rot6d_to_rotvec(const float* r) {
  Eigen::Matrix<double, 6, 1> d;
  for (int i = 0; i < 6; ++i) d(i) = r[i];
  return math::so3_log(math::rot6d_to_rotation(d));
}

void put_rot6d(const Eigen::Matrix3d& R, std::vector<float>& out) {
  const auto d = math::rotation_to_rot6d(R);
  for (int i = 0; i < 6; ++i) out.push_back(static_cast<float>(d(i)));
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
  for (std::size_t t = 0; t < T; ++t) {
    for (int which = 0; which < 2; ++which) {
      const float* r = which == 0 ? &eef_rot6d[6 * t] : &actions[kActionDim * t + 3];
      const double e = rot6d_error(r);
      if (!(e <= kRotTolerance))
        throw std::invalid_argument(std::string("demo: ") +
                                    (which == 0 ? "eef_rot6d" : "the rot6d of actions") +
                                    " of sample " + std::to_string(t) +
                                    " is not a rotation (its columns are off unit length or "
                                    "orthogonality by " +
                                    std::to_string(e) + ")");
    }
  }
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

// Before appending to /data: it must be amflow's current layout, else the
// file would mix layouts.
void check_appendable_format(const H5::Group& data) {
  const std::int64_t version =
      data.attrExists("format_version") ? read_int_attr(data, "format_version") : 0;
  if (!data.attrExists("format") || read_string_attr(data, "format") != kFormat ||
      version != kFormatVersion)
    throw std::runtime_error("/data is not amflow's format version " +
                             std::to_string(kFormatVersion) + " (format_version " +
                             std::to_string(version) +
                             "): appending would mix layouts; write to a new file");
}

// ... and its samples must come at this demo's rates.
void check_appendable_rates(const H5::Group& data, const DatasetInfo& info) {
  for (const char* key : {"obs_rate_hz", "action_rate_hz"}) {
    const double file_rate = read_double_attr(data, key);
    const double mine = std::string(key) == "obs_rate_hz" ? info.obs_rate_hz : info.action_rate_hz;
    if (std::abs(file_rate - mine) > 1e-9)
      throw std::runtime_error("/data attribute " + std::string(key) + " is " +
                               std::to_string(file_rate) + " Hz but this demo's is " +
                               std::to_string(mine) + " Hz");
  }
}

// A new /data's attributes: amflow's format, rates and frames, and
// robomimic's env_args, so that robomimic's loaders open the file.
void write_data_attrs(H5::Group& data, const DatasetInfo& info) {
  write_string_attr(data, "format", kFormat);
  write_scalar_attr(data, "format_version", H5::PredType::NATIVE_INT64,
                    static_cast<std::int64_t>(kFormatVersion));
  write_string_attr(data, "env", info.env);
  write_scalar_attr(data, "obs_rate_hz", H5::PredType::NATIVE_DOUBLE, info.obs_rate_hz);
  write_scalar_attr(data, "action_rate_hz", H5::PredType::NATIVE_DOUBLE, info.action_rate_hz);
  write_string_attr(data, "frames", kFrames);
  write_string_attr(data, "action_layout", kActionLayout);
  // robomimic's environment metadata (FileUtils.get_env_metadata_from_dataset).
  // There is no robomimic environment wrapper for amflow: type 2 (gym) is a
  // placeholder that lets robomimic load the data, not run rollouts.
  nlohmann::json env_args = {{"env_name", info.env},
                             {"type", 2},
                             {"env_kwargs",
                              {{"control_freq", info.obs_rate_hz},
                               {"obs_rate_hz", info.obs_rate_hz},
                               {"action_rate_hz", info.action_rate_hz},
                               {"source", "amflow"}}}};
  write_string_attr(data, "env_args", env_args.dump());
}

// A demo's rotations as the file stores them, rotation vectors (so that
// other tools need not know amflow's rot6d): the EE's [T, 3], and the
// actions [T, 7] = position, rotation vector, gripper width.
struct FileRows {
  std::vector<float> rotvec, actions;
};

FileRows file_rows(const Demo& demo) {
  const auto T = static_cast<hsize_t>(demo.size());
  FileRows rows;
  rows.rotvec.reserve(3 * T);
  rows.actions.reserve(7 * T);
  for (hsize_t t = 0; t < T; ++t) {
    const Eigen::Vector3d r = rot6d_to_rotvec(&demo.eef_rot6d[6 * t]);
    const Eigen::Vector3d ra = rot6d_to_rotvec(&demo.actions[kActionDim * t + 3]);
    for (int i = 0; i < 3; ++i) rows.rotvec.push_back(static_cast<float>(r(i)));
    for (int i = 0; i < 3; ++i) rows.actions.push_back(demo.actions[kActionDim * t + i]);
    for (int i = 0; i < 3; ++i) rows.actions.push_back(static_cast<float>(ra(i)));
    rows.actions.push_back(demo.actions[kActionDim * t + 9]);
  }
  return rows;
}

// The demo's arrays and attributes into its new group g and g/obs.
void write_demo_group(H5::Group& g, H5::Group& obs, const Demo& demo) {
  const auto T = static_cast<hsize_t>(demo.size());
  write_array(obs, "camera0_rgb", H5::PredType::NATIVE_UINT8, demo.rgb,
              {T, static_cast<hsize_t>(demo.height), static_cast<hsize_t>(demo.width), 3}, true);
  const FileRows rows = file_rows(demo);
  std::vector<double> rewards(T, 0.0);
  std::vector<std::int64_t> dones(T, 0);
  if (T > 0) {
    dones[T - 1] = 1;                           // robomimic: 1 where the episode ends
    rewards[T - 1] = demo.success ? 1.0 : 0.0;  // a sparse task reward
  }
  write_array(obs, "robot0_eef_pos", H5::PredType::NATIVE_FLOAT, demo.eef_pos, {T, 3});
  write_array(obs, "robot0_eef_rot_axis_angle", H5::PredType::NATIVE_FLOAT, rows.rotvec, {T, 3});
  write_array(obs, "robot0_gripper_width", H5::PredType::NATIVE_FLOAT, demo.gripper_width, {T, 1});
  write_array(obs, "timestamp", H5::PredType::NATIVE_DOUBLE, demo.timestamp, {T});
  write_array(g, "actions", H5::PredType::NATIVE_FLOAT, rows.actions, {T, 7});
  write_array(g, "rewards", H5::PredType::NATIVE_DOUBLE, rewards, {T});
  write_array(g, "dones", H5::PredType::NATIVE_INT64, dones, {T});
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
}

// Writes the next demo into the open file; returns its group's name.
std::string write_demo(H5::H5File& file, const Demo& demo, const DatasetInfo& info) {
  H5::Group data = exists(file, "data") ? file.openGroup("data") : file.createGroup("data");
  std::int64_t n = 0, total = 0;
  if (data.attrExists("num_demos")) {
    check_appendable_format(data);
    n = read_int_attr(data, "num_demos");
    total = read_int_attr(data, "total");
    check_appendable_rates(data, info);
  } else {
    write_data_attrs(data, info);
  }
  const std::string name = "demo_" + std::to_string(n);
  H5::Group g = data.createGroup(name);
  H5::Group obs = g.createGroup("obs");
  write_demo_group(g, obs, demo);
  const auto T = static_cast<hsize_t>(demo.size());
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

// The first of `names` that `g` has, or "".
std::string first_of(const H5::Group& g, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (exists(g, n)) return n;
  return "";
}

std::string join(std::initializer_list<const char*> names) {
  std::string s;
  for (const char* n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

std::vector<hsize_t> extent(const H5::Group& g, const std::string& name) {
  const H5::DataSpace sp = g.openDataSet(name).getSpace();
  const int nd = sp.getSimpleExtentNdims();
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0) sp.getSimpleExtentDims(d.data());
  return d;
}

// The demonstration groups: amflow's count them in num_demos; robomimic's
// are every demo_<n>, in the order of n (as robomimic sorts them).
std::vector<std::string> demo_names(const H5::Group& data, bool amflow) {
  const hsize_t members = data.getNumObjs();
  std::vector<std::string> names;
  if (amflow) {
    const std::int64_t n = read_int_attr(data, "num_demos");
    // reserve() of a negative or huge count threw std::length_error (not
    // the documented runtime_error): a count beyond /data's members is an error.
    if (n < 0 || static_cast<hsize_t>(n) > members)
      throw std::runtime_error("/data has num_demos = " + std::to_string(n) + " but " +
                               std::to_string(members) + " members");
    for (std::int64_t i = 0; i < n; ++i) names.push_back("demo_" + std::to_string(i));
    return names;
  }
  std::vector<std::pair<std::uint64_t, std::string>> found;
  for (hsize_t i = 0; i < members; ++i) {
    const std::string m = data.getObjnameByIdx(i);
    if (m.size() > 5 && m.compare(0, 5, "demo_") == 0 &&
        m.find_first_not_of("0123456789", 5) == std::string::npos && m.size() < 5 + 19)
      found.emplace_back(std::stoull(m.substr(5)), m);
  }
  std::sort(found.begin(), found.end());
  for (auto& f : found) names.push_back(std::move(f.second));
  if (names.empty()) throw std::runtime_error("/data has no demo_<n> groups");
  return names;
}

// The rate of a file without amflow's attributes: robomimic's env_args
// (robosuite's env_kwargs.control_freq).
double foreign_rate(const H5::Group& data) {
  if (!data.attrExists("env_args"))
    throw std::runtime_error(
        "/data has neither obs_rate_hz nor env_args (robomimic): the samples' rate is unknown");
  nlohmann::json j = nlohmann::json::parse(read_string_attr(data, "env_args"), nullptr, false);
  const nlohmann::json* f = nullptr;
  if (j.is_object() && j.contains("env_kwargs") && j["env_kwargs"].is_object() &&
      j["env_kwargs"].contains("control_freq"))
    f = &j["env_kwargs"]["control_freq"];
  if (!f || !f->is_number() || !(f->get<double>() > 0) || !(f->get<double>() < 1e6))
    throw std::runtime_error(
        "/data attribute env_args has no env_kwargs.control_freq (a rate in Hz) and /data has no "
        "obs_rate_hz: the samples' rate is unknown");
  return f->get<double>();
}

// amflow's own files name their format: it must be amflow's, in a version
// this reader knows.
void check_amflow_format(const H5::Group& data) {
  const std::string format = read_string_attr(data, "format");
  if (format != kFormat)
    throw std::runtime_error("/data attribute format is '" + format + "', expected '" +
                             std::string(kFormat) + "' (or none: robomimic's layout)");
  const std::int64_t version = read_int_attr(data, "format_version");
  if (version != 1 && version != 2)
    throw std::runtime_error("/data has format_version " + std::to_string(version) +
                             "; this amflow reads 1 and 2");
}

// The dataset's environment and rates: amflow's attributes, or a foreign
// file's obs_rate_hz or robomimic's env_args (one rate for both).
DatasetInfo read_info(const H5::Group& data, bool amflow) {
  DatasetInfo meta;
  if (amflow) {
    meta.env = read_string_attr(data, "env");
    meta.obs_rate_hz = read_double_attr(data, "obs_rate_hz");
    meta.action_rate_hz = read_double_attr(data, "action_rate_hz");
  } else {
    meta.obs_rate_hz = meta.action_rate_hz =
        data.attrExists("obs_rate_hz") ? read_double_attr(data, "obs_rate_hz") : foreign_rate(data);
    meta.env = "robomimic layout";
    if (data.attrExists("env_args")) {
      const auto j = nlohmann::json::parse(read_string_attr(data, "env_args"), nullptr, false);
      if (j.is_object() && j.contains("env_name") && j["env_name"].is_string())
        meta.env = j["env_name"].get<std::string>();
    }
  }
  if (!(meta.obs_rate_hz > 0) || !(meta.obs_rate_hz < 1e6))
    throw std::runtime_error("/data has a rate of " + std::to_string(meta.obs_rate_hz) +
                             " Hz; expected a positive rate");
  return meta;
}

// The names a demo's observations go by, in the order they are looked for:
// amflow's (robomimic's), UMI's, then robomimic's other forms.
constexpr std::initializer_list<const char*> kGripperKeys = {
    "robot0_gripper_width", "gripper_width", "robot0_gripper_qpos"};
constexpr std::initializer_list<const char*> kPosKeys = {"robot0_eef_pos", "eef_pos"};
constexpr std::initializer_list<const char*> kRotKeys = {"robot0_eef_rot_axis_angle", "eef_rot6d",
                                                         "robot0_eef_quat"};

H5::Group open_group(const H5::Group& parent, const std::string& name, const std::string& where) {
  if (!exists(parent, name)) throw std::runtime_error("missing group " + where);
  return parent.openGroup(name);
}

// One demonstration group, /data/<name>, into amflow's Demo (rotations as
// rot6d, actions [T, 10]) from whichever names and rotation forms the file
// uses. With Depth::metadata every array's presence, shape and size is
// checked but no element is read. Each read_* is one of the demo's arrays.
class DemoReader {
 public:
  DemoReader(const H5::Group& data, const std::string& name, std::size_t cap, Depth depth)
      : where_("/data/" + name),
        wobs_(where_ + "/obs"),
        cap_(cap),
        depth_(depth),
        g_(open_group(data, name, where_)),
        obs_(open_group(g_, "obs", wobs_)) {}

  Demo read(const ReadOptions& opts, double obs_rate_hz) {
    Demo d;
    read_gripper(d);
    read_image(d, image_key(opts));
    d.eef_pos = read_array<float>(obs_, need(kPosKeys, "the EE position"),
                                  H5::PredType::NATIVE_FLOAT, {T_, 3}, wobs_, cap_, depth_);
    read_orientation(d);
    read_timestamps(d, obs_rate_hz);
    read_actions(d);
    read_attributes(d);
    return d;
  }

 private:
  // The first of `names` that obs/ has; throws naming them all if none.
  std::string need(std::initializer_list<const char*> names, const char* what) const {
    const std::string k = first_of(obs_, names);
    if (k.empty())
      throw std::runtime_error("missing dataset " + wobs_ + "/" + *names.begin() + " (" + what +
                               "; any of: " + join(names) + ")");
    return k;
  }

  // The sample count comes from the gripper's extent (read even when only
  // the metadata is, so the other arrays' shapes are checked).
  void read_gripper(Demo& d) {
    const std::string gk = need(kGripperKeys, "the gripper width");
    const bool qpos = gk == "robot0_gripper_qpos";
    const auto gdims = extent(obs_, gk);
    if (gdims.size() != 2)
      throw std::runtime_error("dataset " + wobs_ + "/" + gk + " is not [T, " + (qpos ? "2" : "1") +
                               "]");
    T_ = gdims[0];
    auto gw = read_array<float>(obs_, gk, H5::PredType::NATIVE_FLOAT, {T_, qpos ? 2u : 1u}, wobs_,
                                cap_, depth_);
    if (qpos) {  // robomimic: the two fingers' joint positions; the width is their distance
      for (hsize_t t = 0; t < T_ && !gw.empty(); ++t) gw[t] = std::abs(gw[2 * t] - gw[2 * t + 1]);
      gw.resize(gw.empty() ? 0 : T_);
    }
    d.gripper_width = std::move(gw);
  }

  // The camera: the one named, else camera0_rgb, else the only [T, H, W, 3]
  // dataset (a file with several must name one).
  std::string image_key(const ReadOptions& opts) const {
    std::string ik = opts.image_key;
    if (ik.empty()) {
      ik = exists(obs_, "camera0_rgb") ? "camera0_rgb" : "";
      if (ik.empty()) {
        std::vector<std::string> candidates;
        for (hsize_t i = 0; i < obs_.getNumObjs(); ++i) {
          const std::string m = obs_.getObjnameByIdx(i);
          if (obs_.getObjTypeByIdx(i) != H5G_DATASET) continue;
          const auto e = extent(obs_, m);
          if (e.size() == 4 && e[3] == 3) candidates.push_back(m);
        }
        if (candidates.size() != 1) {
          std::string list;
          for (const auto& c : candidates) list += (list.empty() ? "" : ", ") + c;
          throw std::runtime_error(
              "missing dataset " + wobs_ + "/camera0_rgb, and " +
              (candidates.empty() ? std::string("no other [T, H, W, 3] image")
                                  : "several [T, H, W, 3] images (" + list + ")") +
              ": name the camera (ReadOptions::image_key, `dataset_image_key` when training)");
        }
        ik = candidates[0];
      }
    }
    return ik;
  }

  void read_image(Demo& d, const std::string& ik) {
    if (!exists(obs_, ik)) throw std::runtime_error("missing dataset " + wobs_ + "/" + ik);
    const auto dims = extent(obs_, ik);
    if (dims.size() != 4 || dims[3] != 3)
      throw std::runtime_error("dataset " + wobs_ + "/" + ik + " is not [T, H, W, 3]");
    // An int image size: larger extents would wrap (to 0 or below).
    if (dims[1] < 1 || dims[2] < 1 || dims[1] > 65535 || dims[2] > 65535)
      throw std::runtime_error("dataset " + wobs_ + "/" + ik + " has an image size of " +
                               std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                               "; expected 1 to 65535 pixels each way");
    if (obs_.openDataSet(ik).getDataType().getSize() != 1)
      throw std::runtime_error("dataset " + wobs_ + "/" + ik +
                               " is not of 8-bit pixels (robomimic stores images as uint8)");
    d.height = static_cast<int>(dims[1]);
    d.width = static_cast<int>(dims[2]);
    d.rgb = read_array<std::uint8_t>(obs_, ik, H5::PredType::NATIVE_UINT8,
                                     {T_, dims[1], dims[2], 3}, wobs_, cap_, depth_);
  }

  // The EE orientation as rot6d, from rot6d, a quaternion or a rotation
  // vector, each sample checked to be a rotation.
  void read_orientation(Demo& d) {
    const std::string rk = need(kRotKeys, "the EE orientation");
    const hsize_t width = rk == "eef_rot6d" ? 6 : rk == "robot0_eef_quat" ? 4 : 3;
    const auto r =
        read_array<float>(obs_, rk, H5::PredType::NATIVE_FLOAT, {T_, width}, wobs_, cap_, depth_);
    for (std::size_t t = 0; t < r.size() / width; ++t) {
      const float* v = &r[width * t];
      const std::string at = wobs_ + "/" + rk + " sample " + std::to_string(t);
      if (width == 6) {
        if (!(rot6d_error(v) <= kRotTolerance))
          throw std::runtime_error(at + " is not a rotation (rot6d)");
        d.eef_rot6d.insert(d.eef_rot6d.end(), v, v + 6);
      } else if (width == 4) {  // robomimic/robosuite: x y z w
        const Eigen::Quaterniond q(v[3], v[0], v[1], v[2]);
        if (!(std::abs(q.norm() - 1) < 1e-2))
          throw std::runtime_error(at + " is not a unit quaternion (norm " +
                                   std::to_string(q.norm()) + ")");
        put_rot6d(q.normalized().toRotationMatrix(), d.eef_rot6d);
      } else {
        const Eigen::Vector3d w(v[0], v[1], v[2]);
        if (!w.allFinite() || w.norm() > 1e3)
          throw std::runtime_error(at + " is not a rotation vector");
        put_rot6d(math::so3_exp(w), d.eef_rot6d);
      }
    }
  }

  // The file's timestamps, or the sample times at the dataset's rate.
  void read_timestamps(Demo& d, double obs_rate_hz) {
    if (exists(obs_, "timestamp")) {
      d.timestamp = read_array<double>(obs_, "timestamp", H5::PredType::NATIVE_DOUBLE, {T_}, wobs_,
                                       cap_, depth_);
    } else if (depth_ == Depth::full) {
      for (hsize_t t = 0; t < T_; ++t) d.timestamp.push_back(static_cast<double>(t) / obs_rate_hz);
    }
  }

  // The actions as amflow's [T, 10] rows, from robomimic's [T, 7] (rotation
  // vector) or amflow's own, each rotation checked.
  void read_actions(Demo& d) {
    if (!exists(g_, "actions")) throw std::runtime_error("missing dataset " + where_ + "/actions");
    const auto adims = extent(g_, "actions");
    const hsize_t aw = adims.size() == 2 ? adims[1] : 0;
    if (aw != 7 && aw != static_cast<hsize_t>(kActionDim))
      throw std::runtime_error("dataset " + where_ +
                               "/actions is not [T, 7] (position, rotation vector, gripper "
                               "width) or amflow's [T, 10]");
    const auto a = read_array<float>(g_, "actions", H5::PredType::NATIVE_FLOAT, {T_, aw}, where_,
                                     cap_, depth_);
    for (std::size_t t = 0; t < a.size() / aw; ++t) {
      const float* v = &a[aw * t];
      const std::string at = where_ + "/actions sample " + std::to_string(t);
      d.actions.insert(d.actions.end(), v, v + 3);
      if (aw == 7) {
        const Eigen::Vector3d w(v[3], v[4], v[5]);
        if (!w.allFinite() || w.norm() > 1e3)
          throw std::runtime_error(at + " has no rotation vector in columns 3 to 5");
        put_rot6d(math::so3_exp(w), d.actions);
        d.actions.push_back(v[6]);
      } else {
        if (!(rot6d_error(v + 3) <= kRotTolerance))
          throw std::runtime_error(at + " has no rotation (rot6d) in columns 3 to 8");
        d.actions.insert(d.actions.end(), v + 3, v + 10);
      }
    }
  }

  // amflow's episode attributes, where the file has them.
  void read_attributes(Demo& d) const {
    if (g_.attrExists("seed")) {
      std::uint64_t s = 0;
      g_.openAttribute("seed").read(H5::PredType::NATIVE_UINT64, &s);
      d.seed = s;
    }
    if (g_.attrExists("success")) d.success = read_int_attr(g_, "success") != 0;
    if (g_.attrExists("hole_center"))
      g_.openAttribute("hole_center").read(H5::PredType::NATIVE_DOUBLE, d.hole_center);
  }

  const std::string where_, wobs_;  // the group's and its obs/'s paths, for messages
  const std::size_t cap_;           // max_dataset_bytes() of the file
  const Depth depth_;
  const H5::Group g_, obs_;
  hsize_t T_ = 0;  // the sample count, from the gripper's extent
};

std::vector<Demo> read_demos_in_process(const std::string& path, DatasetInfo* info,
                                        const ReadOptions& opts, Depth depth) {
  H5::Exception::dontPrint();
  try {
    const std::size_t cap = max_dataset_bytes(std::filesystem::file_size(path));
    const H5::H5File file(path, H5F_ACC_RDONLY);
    if (!exists(file, "data"))
      throw std::runtime_error("no /data group (neither amflow's nor robomimic's layout)");
    const H5::Group data = file.openGroup("data");
    // amflow's own files name their format; any other file is read as
    // robomimic's layout, with UMI's or robomimic's observation names.
    const bool amflow = data.attrExists("format");
    if (amflow) check_amflow_format(data);
    const DatasetInfo meta = read_info(data, amflow);
    if (info) *info = meta;
    const std::vector<std::string> names = demo_names(data, amflow);
    std::vector<Demo> demos;
    demos.reserve(names.size());
    for (const std::string& name : names) {
      Demo d = DemoReader(data, name, cap, depth).read(opts, meta.obs_rate_hz);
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

void check_in_child(const std::string& path, const ReadOptions& opts, Depth depth) {
  const internal::ChildOutcome child = internal::run_in_child(
      [&](int fd) {
        // Freed memory filled with a pattern, so that a use after free
        // inside libhdf5 reads garbage and fails here rather than passing
        // silently.
        mallopt(M_PERTURB, 0xa5);
        try {
          DatasetInfo scratch;  // the attributes the parent may read, read here too
          read_demos_in_process(path, &scratch, opts, depth);
          return 0;
        } catch (const std::exception& e) {
          internal::write_all(fd, e.what(), std::strlen(e.what()));
          return 3;
        }
      },
      std::chrono::milliseconds(kChildTimeoutMs));
  if (!child.started) return;  // no check possible: read in process as before
  const int st = child.status;
  const std::string what =
      depth == Depth::full ? "reading the file" : "reading the file's metadata";
  if (child.timed_out)
    throw std::runtime_error("dataset '" + path + "': libhdf5 did not finish " + what + " in " +
                             std::to_string(kChildTimeoutMs / 1000) +
                             " s (a corrupt file; the reading process was killed)");
  if (WIFSIGNALED(st))
    throw std::runtime_error("dataset '" + path + "': libhdf5 crashed with signal " +
                             internal::signal_text(WTERMSIG(st)) + " " + what +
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

std::vector<Demo> read_demos(const std::string& path, DatasetInfo* info, const ReadOptions& opts) {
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
  check_in_child(path, opts, !ec && bytes <= kChildReadsAll ? Depth::full : Depth::metadata);
  return read_demos_in_process(path, info, opts, Depth::full);
}

}  // namespace amflow::policy
