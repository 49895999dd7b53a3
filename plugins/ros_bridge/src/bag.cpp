// BagWriter and BagReader over rosbag's C++ API. rosbag's exceptions
// (rosbag::BagException and its kin, all ros::Exception) are caught at this
// boundary and rethrown as std::runtime_error naming the file and topic. A
// bag whose index rosbag cannot read is read by bag_scan (its whole chunks)
// and deserialized here, through the same conversions.

#include "amflow/ros_bridge/bag.hpp"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <boost/make_shared.hpp>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>

#include "amflow/ros_bridge/convert.hpp"
#include "bag_scan.hpp"

namespace amflow::ros_bridge {
namespace {

// The ROS type(s) each BagPayload alternative is read from, by index.
const char* const kPayloadTypes[] = {
    "sensor_msgs/Imu",        "sensor_msgs/PointCloud2",     "sensor_msgs/Image",
    "sensor_msgs/JointState", "geometry_msgs/PoseStamped",   "nav_msgs/Odometry",
    "nav_msgs/Path",          "geometry_msgs/WrenchStamped", "tf2_msgs/TFMessage"};
static_assert(std::size(kPayloadTypes) == std::variant_size_v<BagPayload>);

bool payload_accepts(std::size_t index, const std::string& type) {
  return type == kPayloadTypes[index] ||
         (index == 2 && type == "sensor_msgs/CompressedImage");  // ImageData
}

std::string expected_types(std::size_t index) {
  return index == 2 ? "sensor_msgs/Image or sensor_msgs/CompressedImage" : kPayloadTypes[index];
}

std::string convertible_types() {
  std::string s;
  for (const char* t : kPayloadTypes) s += std::string(s.empty() ? "" : ", ") + t;
  return s + ", sensor_msgs/CompressedImage";
}

}  // namespace

// ================================================================ writer

struct BagWriter::Impl {
  std::string path;
  ResolvedOptions o;
  rosbag::Bag bag;
  bool open = false;
  std::map<std::string, std::string> topic_types;

  std::string where(const std::string& topic, const std::string& type) const {
    return "BagWriter('" + path + "'): topic '" + topic + "' (" + type + "): ";
  }

  template <class M>
  void put(const std::string& topic, const M& msg, const ros::Time& stamp) {
    const std::string type = ros::message_traits::datatype(msg);
    if (!open) throw std::runtime_error(where(topic, type) + "the bag is closed");
    if (topic.empty()) throw std::runtime_error(where(topic, type) + "empty topic name");
    const auto [it, inserted] = topic_types.emplace(topic, type);
    if (!inserted && it->second != type)
      throw std::runtime_error(where(topic, type) + "the topic already holds " + it->second);
    // rosbag refuses record times below TIME_MIN (1 ns); the header keeps 0.
    const ros::Time record = stamp < ros::TIME_MIN ? ros::TIME_MIN : stamp;
    try {
      bag.write(topic, record, msg);
    } catch (const std::exception& e) {
      throw std::runtime_error(where(topic, type) + e.what());
    }
  }

  template <class In, class M>
  void convert_and_put(const std::string& topic, const In& in, M* msg) {
    std::string why;
    if (!to_ros(in, o, msg, &why))
      throw std::runtime_error(where(topic, ros::message_traits::datatype(*msg)) + why);
    put(topic, *msg, msg->header.stamp);
  }
};

BagWriter::BagWriter(const std::string& path, const ConvertOptions& options,
                     BagCompression compression)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->o = resolve_options(options);
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
    impl_->bag.setCompression(compression == BagCompression::kLz4 ? rosbag::compression::LZ4
                              : compression == BagCompression::kBz2
                                  ? rosbag::compression::BZ2
                                  : rosbag::compression::Uncompressed);
  } catch (const std::exception& e) {
    throw std::runtime_error("BagWriter: cannot create '" + path + "': " + e.what());
  }
  impl_->open = true;
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; close() reports
  }
}

void BagWriter::write(const std::string& topic, const ImuData& m) {
  sensor_msgs::Imu msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& topic, const CloudData& m) {
  sensor_msgs::PointCloud2 msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& topic, const ImageData& m) {
  sensor_msgs::Image msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write_compressed(const std::string& topic, const ImageData& m) {
  sensor_msgs::CompressedImage msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& topic, const JointStateData& m,
                      const std::string& reference_topic) {
  sensor_msgs::JointState msg;
  impl_->convert_and_put(topic, m, &msg);
  if (reference_topic.empty() || m.reference.empty()) return;
  sensor_msgs::JointState ref;
  std::string why;
  if (!to_ros_reference(m, impl_->o, &ref, &why))
    throw std::runtime_error(impl_->where(reference_topic, "sensor_msgs/JointState") + why);
  impl_->put(reference_topic, ref, ref.header.stamp);
}
void BagWriter::write(const std::string& topic, const PoseData& m) {
  geometry_msgs::PoseStamped msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& topic, const BaseStateData& m) {
  nav_msgs::Odometry msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& topic, const EePlanData& m) {
  nav_msgs::Path msg;
  impl_->convert_and_put(topic, m, &msg);
}
void BagWriter::write(const std::string& wrench_topic, const std::string& joints_topic,
                      const WholeBodyCommandData& m) {
  geometry_msgs::WrenchStamped wrench;
  sensor_msgs::JointState joints;
  std::string why;
  if (!to_ros(m, impl_->o, &wrench, &joints, &why))
    throw std::runtime_error(impl_->where(wrench_topic, "geometry_msgs/WrenchStamped") + why);
  impl_->put(wrench_topic, wrench, wrench.header.stamp);
  impl_->put(joints_topic, joints, joints.header.stamp);
}
void BagWriter::write(const std::string& topic, const TfData& m, std::int64_t record_ns) {
  tf2_msgs::TFMessage msg;
  ros::Time t;
  std::string why;
  if (!to_ros(m.transforms, impl_->o, &msg, &why) || !to_ros_time(record_ns, impl_->o, &t, &why))
    throw std::runtime_error(impl_->where(topic, "tf2_msgs/TFMessage") + why);
  impl_->put(topic, msg, t);
}
void BagWriter::write_clock(const std::string& topic, std::int64_t now_ns) {
  rosgraph_msgs::Clock msg;
  std::string why;
  if (!to_ros_clock(now_ns, impl_->o, &msg, &why))
    throw std::runtime_error(impl_->where(topic, "rosgraph_msgs/Clock") + why);
  impl_->put(topic, msg, msg.clock);
}

void BagWriter::close() {
  if (!impl_->open) return;
  impl_->open = false;
  try {
    impl_->bag.close();
  } catch (const std::exception& e) {
    throw std::runtime_error("BagWriter: closing '" + impl_->path + "': " + e.what());
  }
}

const std::string& BagWriter::path() const { return impl_->path; }

// ================================================================ reader

namespace {

// A message of a bag read without its index: the part of
// rosbag::MessageInstance's interface that BagReader uses.
struct RawMessage {
  const bag_scan::Connection* connection;
  ros::Time time;
  const std::uint8_t* data;
  std::uint32_t size;

  const std::string& getTopic() const { return connection->topic; }
  const std::string& getDataType() const { return connection->type; }
  const std::string& getMD5Sum() const { return connection->md5sum; }
  const ros::Time& getTime() const { return time; }

  // Null for another definition of the type, as MessageInstance's.
  template <class M>
  boost::shared_ptr<M> instantiate() const {
    const std::string md5 = ros::message_traits::md5sum<M>();
    if (md5 != "*" && connection->md5sum != "*" && md5 != connection->md5sum) return nullptr;
    auto msg = boost::make_shared<M>();
    ros::serialization::IStream in(const_cast<std::uint8_t*>(data), size);
    ros::serialization::deserialize(in, *msg);
    return msg;
  }
};

// What the file header says of the index that rosbag could not read.
std::string index_cause(const bag_scan::FileHeader& h) {
  if (h.index_pos == 0) return "has no index (its writer never closed it)";
  if (h.index_pos >= h.file_size)
    return "is cut off before its index (the file has " + std::to_string(h.file_size) +
           " bytes; its index was to start at byte " + std::to_string(h.index_pos) + ")";
  return "has a cut-off or damaged index (from byte " + std::to_string(h.index_pos) + " of its " +
         std::to_string(h.file_size) + " bytes)";
}

}  // namespace

std::string BagRecovery::lost() const {
  if (lost_bytes == 0) return "nothing";
  std::string s = "the last " + std::to_string(lost_bytes) + " bytes, from byte " +
                  std::to_string(lost_from) + ": " + lost_what;
  if (!lost_messages_counted) return s + ", whose messages cannot be counted";
  return s + ", " +
         (lost_messages == 0   ? std::string("no whole message")
          : lost_messages == 1 ? std::string("1 whole message")
                               : std::to_string(lost_messages) + " whole messages");
}

struct BagReader::Impl {
  std::string path;
  ResolvedOptions o;
  rosbag::Bag bag;
  std::map<std::string, TopicInfo> topics;
  BagRecovery recovery;

  // A bag read without its index: its whole chunks, their messages in
  // record-time order (file order among equal times, a stable sort).
  struct Recovered {
    bag_scan::Scan scan;
    std::vector<std::size_t> order;  // into scan.messages
    std::unique_ptr<bag_scan::ChunkReader> chunks;
  };
  std::unique_ptr<Recovered> recovered;

  std::string where() const { return "BagReader('" + path + "'): "; }

  std::string topic_list() const {
    std::string s;
    for (const auto& [name, info] : topics)
      s += std::string(s.empty() ? "" : ", ") + name + " (" + info.type + ")";
    return s.empty() ? "none" : s;
  }

  const TopicInfo& topic(const std::string& name) const {
    const auto it = topics.find(name);
    if (it == topics.end())
      throw std::runtime_error(where() + "no topic '" + name + "'; the bag has: " + topic_list());
    return it->second;
  }

  // Msg: rosbag::MessageInstance or RawMessage.
  template <class M, class Msg>
  boost::shared_ptr<M> instantiate(const Msg& m) const {
    boost::shared_ptr<M> msg = m.template instantiate<M>();
    if (!msg)
      throw std::runtime_error(where() + "topic '" + m.getTopic() + "': " + m.getDataType() +
                               " with md5sum " + m.getMD5Sum() +
                               ", not the definition this build knows");
    return msg;
  }

  template <class Msg>
  BagPayload convert(const Msg& m) const {
    const std::string& type = m.getDataType();
    std::string why;
    bool ok = false;
    BagPayload out;
    if (type == "sensor_msgs/Imu") {
      ImuData d;
      ok = from_ros(*instantiate<sensor_msgs::Imu>(m), o, &d, &why);
      out = d;
    } else if (type == "sensor_msgs/PointCloud2") {
      CloudData d;
      ok = from_ros(*instantiate<sensor_msgs::PointCloud2>(m), o, &d, &why);
      out = std::move(d);
    } else if (type == "sensor_msgs/Image") {
      ImageData d;
      ok = from_ros(*instantiate<sensor_msgs::Image>(m), o, &d, &why);
      out = std::move(d);
    } else if (type == "sensor_msgs/CompressedImage") {
      ImageData d;
      ok = from_ros(*instantiate<sensor_msgs::CompressedImage>(m), o, &d, &why);
      out = std::move(d);
    } else if (type == "sensor_msgs/JointState") {
      JointStateData d;
      ok = from_ros(*instantiate<sensor_msgs::JointState>(m), o, &d, &why);
      out = std::move(d);
    } else if (type == "geometry_msgs/PoseStamped") {
      PoseData d;
      ok = from_ros(*instantiate<geometry_msgs::PoseStamped>(m), o, &d, &why);
      out = d;
    } else if (type == "nav_msgs/Odometry") {
      BaseStateData d;
      ok = from_ros(*instantiate<nav_msgs::Odometry>(m), o, &d, &why);
      out = d;
    } else if (type == "nav_msgs/Path") {
      EePlanData d;
      ok = from_ros(*instantiate<nav_msgs::Path>(m), o, &d, &why);
      out = std::move(d);
    } else if (type == "geometry_msgs/WrenchStamped") {
      const auto w = instantiate<geometry_msgs::WrenchStamped>(m);
      WrenchData d;
      d.stamp_ns = from_ros_time(w->header.stamp, o);
      d.force = {w->wrench.force.x, w->wrench.force.y, w->wrench.force.z};
      d.torque = {w->wrench.torque.x, w->wrench.torque.y, w->wrench.torque.z};
      ok = true;
      out = d;
    } else if (type == "tf2_msgs/TFMessage") {
      TfData d;
      ok = from_ros(*instantiate<tf2_msgs::TFMessage>(m), o, &d.transforms, &why);
      out = std::move(d);
    } else {
      throw std::runtime_error(where() + "topic '" + m.getTopic() + "' is " + type +
                               ", which ros_bridge does not convert (it converts " +
                               convertible_types() + ")");
    }
    if (!ok)
      throw std::runtime_error(where() + "topic '" + m.getTopic() + "' at " +
                               std::to_string(m.getTime().toNSec()) + " ns: " + why);
    return out;
  }

  // Iterates the messages of `names` (all when empty) in record-time order,
  // as rosbag::MessageInstance or (a recovered bag) RawMessage; rosbag
  // errors met while reading (a damaged chunk) become located errors.
  template <class F>
  void iterate(const std::vector<std::string>& names, F&& f) const {
    for (const auto& n : names) topic(n);  // absent topics fail before anything is read
    try {
      if (recovered) return iterate_recovered(names, f);
      rosbag::View view =
          names.empty() ? rosbag::View(bag) : rosbag::View(bag, rosbag::TopicQuery(names));
      for (const rosbag::MessageInstance& m : view) f(m);
    } catch (const ros::Exception& e) {  // rosbag::BagException and its kin
      throw std::runtime_error(where() + "reading: " + e.what());
    }
  }

  template <class F>
  void iterate_recovered(const std::vector<std::string>& names, F& f) const {
    std::set<std::uint32_t> wanted;
    for (const auto& [id, c] : recovered->scan.connections)
      if (names.empty() || std::find(names.begin(), names.end(), c.topic) != names.end())
        wanted.insert(id);
    for (const std::size_t i : recovered->order) {
      const bag_scan::MessageRef& m = recovered->scan.messages[i];
      if (!wanted.count(m.conn)) continue;
      const std::uint8_t* data = nullptr;
      try {
        data = recovered->chunks->data(m);
      } catch (const std::exception& e) {
        throw std::runtime_error(where() + "reading: " + e.what());
      }
      f(RawMessage{&recovered->scan.connections.at(m.conn), ros::Time(m.sec, m.nsec), data,
                   m.size});
    }
  }

  void add_topic(const std::string& name, const std::string& type) {
    TopicInfo& t = topics[name];
    if (!t.type.empty() && t.type != type)
      throw std::runtime_error("topic '" + name + "' holds both " + t.type + " and " + type);
    t.topic = name;
    t.type = type;
  }

  // Through rosbag's index.
  void read_index() {
    rosbag::View view(bag);
    for (const rosbag::ConnectionInfo* c : view.getConnections()) add_topic(c->topic, c->datatype);
    for (auto& [name, t] : topics) t.count = rosbag::View(bag, rosbag::TopicQuery(name)).size();
  }

  // Without it: the whole chunks, read in file order (bag_scan).
  void recover(const bag_scan::FileHeader& header, const std::string& rosbag_error) {
    const std::string bag_name = "BagReader: '" + path + "' ";
    auto r = std::make_unique<Recovered>();
    try {
      r->scan = bag_scan::scan(path, header);
    } catch (const std::exception& e) {
      throw std::runtime_error(bag_name + index_cause(header) + " (rosbag: " + rosbag_error +
                               "), and reading its chunks in order failed: " + e.what());
    }
    const bag_scan::Scan& s = r->scan;
    if (!s.index_missing)  // a whole index that rosbag refused: not a cut-off bag
      throw std::runtime_error(bag_name + "is not a readable ROS 1 bag: " + rosbag_error);
    recovery.recovered = true;
    recovery.cause = index_cause(header);
    recovery.file_bytes = header.file_size;
    recovery.chunks = s.chunks.size();
    recovery.messages = s.messages.size();
    recovery.lost_from = s.lost_from;
    recovery.lost_bytes = header.file_size - s.lost_from;
    recovery.lost_what = s.lost_what;
    recovery.lost_messages = s.lost_messages;
    recovery.lost_messages_counted = s.lost_messages_counted;
    recovery.cut_after_chunk = s.cut_after_chunk;
    if (s.chunks.empty())
      throw std::runtime_error(
          bag_name + recovery.cause +
          " and has no whole chunk, so no message to read; lost: " + recovery.lost());
    for (const auto& [id, c] : s.connections) add_topic(c.topic, c.type);
    std::map<std::uint32_t, std::size_t> per_connection;
    for (const auto& m : s.messages) ++per_connection[m.conn];
    for (const auto& [id, n] : per_connection) topics[s.connections.at(id).topic].count += n;
    r->order.resize(s.messages.size());
    std::iota(r->order.begin(), r->order.end(), std::size_t{0});
    std::stable_sort(r->order.begin(), r->order.end(), [&](std::size_t a, std::size_t b) {
      const auto& x = s.messages[a];
      const auto& y = s.messages[b];
      return std::pair(x.sec, x.nsec) < std::pair(y.sec, y.nsec);
    });
    try {
      r->chunks = std::make_unique<bag_scan::ChunkReader>(path, r->scan.chunks);
    } catch (const std::exception& e) {
      throw std::runtime_error(bag_name + e.what());
    }
    recovered = std::move(r);
  }
};

BagReader::BagReader(const std::string& path, const ConvertOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->o = resolve_options(options);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error("BagReader: '" + path + "' does not exist or is not a file");
  bag_scan::FileHeader header;
  try {
    header = bag_scan::read_file_header(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("BagReader: '" + path + "': " + e.what());
  }
  if (header.is_v2 && !header.whole)
    throw std::runtime_error("BagReader: '" + path + "' " + header.cut);
  bool opened = false, unindexed = false;
  std::string rosbag_error;  // why rosbag cannot open it
  try {
    impl_->bag.open(path, rosbag::bagmode::Read);
    opened = true;
  } catch (const rosbag::BagUnindexedException& e) {
    rosbag_error = e.what();
    unindexed = true;
  } catch (const std::exception& e) {
    rosbag_error = e.what();
  }
  if (opened) {
    try {
      impl_->read_index();
    } catch (const std::exception& e) {
      throw std::runtime_error("BagReader: '" + path +
                               "' is not a readable ROS 1 bag: " + e.what());
    }
  } else if (header.is_v2) {
    impl_->recover(header, rosbag_error);  // cut off, or never closed: its whole chunks
  } else if (unindexed) {  // a bag 1.2 (rosbag reads those too, when they have an index)
    throw std::runtime_error("BagReader: '" + path +
                             "' has no index (truncated, or its writer never closed it; "
                             "`rosbag reindex` may repair it): " +
                             rosbag_error);
  } else {
    throw std::runtime_error("BagReader: '" + path +
                             "' is not a readable ROS 1 bag: " + rosbag_error);
  }
}

BagReader::~BagReader() = default;

std::vector<TopicInfo> BagReader::topics() const {
  std::vector<TopicInfo> out;
  for (const auto& [name, t] : impl_->topics) out.push_back(t);
  return out;
}

void BagReader::for_each(const std::vector<std::string>& topics,
                         const std::function<void(const BagMessage&)>& f) const {
  impl_->iterate(topics, [&](const auto& m) {
    BagMessage msg{m.getTopic(), m.getDataType(), 0, impl_->convert(m)};
    msg.record_ns = from_ros_time(m.getTime(), impl_->o);
    f(msg);
  });
}

void BagReader::for_each(const std::vector<std::string>& topics,
                         const std::function<void(const BagMessage&)>& f,
                         const ConversionError& on_error) const {
  for (const auto& n : topics) {
    const TopicInfo& t = impl_->topic(n);
    bool known = false;
    for (std::size_t i = 0; i < std::variant_size_v<BagPayload>; ++i)
      known = known || payload_accepts(i, t.type);
    if (!known)
      throw std::runtime_error(impl_->where() + "topic '" + n + "' is " + t.type +
                               ", which ros_bridge does not convert (it converts " +
                               convertible_types() + ")");
  }
  impl_->iterate(topics, [&](const auto& m) {
    const std::int64_t record_ns = from_ros_time(m.getTime(), impl_->o);
    BagPayload payload;
    try {
      payload = impl_->convert(m);
    } catch (const ros::Exception&) {
      throw;  // a damaged bag: iterate() locates it
    } catch (const std::runtime_error& e) {
      if (!on_error) throw;
      on_error(m.getTopic(), record_ns, e.what());
      return;
    }
    f(BagMessage{m.getTopic(), m.getDataType(), record_ns, std::move(payload)});
  });
}

void BagReader::read_into(const std::string& topic, std::size_t expected_index,
                          const std::function<void(const BagPayload&)>& f) const {
  const TopicInfo& t = impl_->topic(topic);
  if (!payload_accepts(expected_index, t.type))
    throw std::runtime_error(impl_->where() + "topic '" + topic + "' is " + t.type + ", expected " +
                             expected_types(expected_index));
  impl_->iterate({topic}, [&](const auto& m) { f(impl_->convert(m)); });
}

std::vector<JointStateData> BagReader::read_joint_states(const std::string& topic,
                                                         const std::string& reference_topic) const {
  std::vector<JointStateData> states = read<JointStateData>(topic);
  if (reference_topic.empty()) return states;
  std::map<std::int64_t, std::vector<double>> refs;
  for (auto& r : read<JointStateData>(reference_topic)) refs[r.stamp_ns] = std::move(r.position);
  for (auto& s : states) {
    const auto it = refs.find(s.stamp_ns);
    if (it != refs.end()) s.reference = it->second;
  }
  return states;
}

std::vector<WholeBodyCommandData> BagReader::read_whole_body_commands(
    const std::string& wrench_topic, const std::string& joints_topic) const {
  for (const auto& [name, type] : {std::pair{wrench_topic, "geometry_msgs/WrenchStamped"},
                                   std::pair{joints_topic, "sensor_msgs/JointState"}}) {
    const TopicInfo& t = impl_->topic(name);
    if (t.type != type)
      throw std::runtime_error(impl_->where() + "topic '" + name + "' is " + t.type +
                               ", expected " + type);
  }
  std::vector<boost::shared_ptr<geometry_msgs::WrenchStamped>> wrenches;
  std::map<std::uint64_t, boost::shared_ptr<sensor_msgs::JointState>> joints;
  impl_->iterate({wrench_topic, joints_topic}, [&](const auto& m) {
    if (m.getTopic() == wrench_topic) {
      wrenches.push_back(impl_->instantiate<geometry_msgs::WrenchStamped>(m));
    } else {
      auto j = impl_->instantiate<sensor_msgs::JointState>(m);
      joints[j->header.stamp.toNSec()] = j;
    }
  });
  std::vector<WholeBodyCommandData> out;
  out.reserve(wrenches.size());
  for (const auto& w : wrenches) {
    const auto it = joints.find(w->header.stamp.toNSec());
    if (it == joints.end())
      throw std::runtime_error(impl_->where() + "the wrench on '" + wrench_topic + "' at " +
                               std::to_string(w->header.stamp.toNSec()) +
                               " ns has no joint references of that stamp on '" + joints_topic +
                               "'");
    WholeBodyCommandData c;
    std::string why;
    if (!from_ros(*w, *it->second, impl_->o, &c, &why))
      throw std::runtime_error(impl_->where() + "'" + wrench_topic + "' + '" + joints_topic +
                               "': " + why);
    out.push_back(std::move(c));
  }
  return out;
}

const std::string& BagReader::path() const { return impl_->path; }

const BagRecovery& BagReader::recovery() const { return impl_->recovery; }

}  // namespace amflow::ros_bridge
