// The record stream of `amflow run --bag` (amflow/ros_bridge/wire.hpp):
// every payload survives encode + decode exactly (from amflow's own
// messages through to_plain(), as the framework sends them), and malformed
// records are named errors. C++20 here; the writer compiles it as C++17.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "amflow/ros_bridge/amflow_adapter.hpp"
#include "amflow/ros_bridge/wire.hpp"
#include "error_of.hpp"

namespace amflow::ros_bridge {
namespace {

using ::testing::HasSubstr;

// Encodes `m` as a message record of topic 7, checks the framing, decodes.
template <class T>
T round_trip(const T& m) {
  std::vector<std::uint8_t> buf;
  wire::append_message(buf, 7, m);
  const wire::RecordHeader h = wire::decode_header(buf.data(), 0);
  EXPECT_EQ(h.kind, wire::Kind::kMessage);
  EXPECT_EQ(h.length, buf.size() - wire::kHeaderSize);
  wire::Reader r(buf.data() + wire::kHeaderSize, h.length, "test");
  EXPECT_EQ(r.get<std::uint32_t>("id"), 7u);
  T out;
  wire::decode(r, out);
  r.finish();
  return out;
}

TEST(BagWire, EveryPayloadRoundTripsExactly) {
  msgs::Imu imu;
  imu.stamp = Time{5'000'001};
  imu.angular_velocity = {0.1, -0.2, 0.3};
  imu.linear_acceleration = {0.01, 0.02, 9.81};
  const msgs::Imu imu2 = from_plain(round_trip(to_plain(imu)));
  EXPECT_EQ(imu2.stamp.ns, imu.stamp.ns);
  EXPECT_EQ(imu2.angular_velocity, imu.angular_velocity);
  EXPECT_EQ(imu2.linear_acceleration, imu.linear_acceleration);

  msgs::PointCloud c;
  c.stamp = Time{100'000'000};
  c.duration = 0.1;
  for (int i = 0; i < 300; ++i)
    c.points.push_back({0.5f * i, -0.25f * i, 1.5f, static_cast<float>(i % 200), 1e-4f * i,
                        static_cast<std::uint8_t>(i % 4)});
  const CloudData c2 = round_trip(to_plain(c));
  ASSERT_EQ(c2.points.size(), c.points.size());
  EXPECT_EQ(c2.stamp_ns, c.stamp.ns);
  EXPECT_EQ(c2.duration, c.duration);
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    EXPECT_EQ(c2.points[i].x, c.points[i].x);
    EXPECT_EQ(c2.points[i].y, c.points[i].y);
    EXPECT_EQ(c2.points[i].z, c.points[i].z);
    EXPECT_EQ(c2.points[i].intensity, c.points[i].intensity);
    EXPECT_EQ(c2.points[i].time_offset, c.points[i].time_offset);
    EXPECT_EQ(c2.points[i].line, c.points[i].line);
  }

  msgs::Image im;
  im.stamp = Time{3};
  im.width = 4;
  im.height = 2;
  im.channels = 3;
  for (int k = 0; k < 24; ++k) im.data.push_back(static_cast<std::uint8_t>(k * 11));
  const ImageData im2 = round_trip(to_plain(im));
  EXPECT_EQ(im2.width, 4);
  EXPECT_EQ(im2.height, 2);
  EXPECT_EQ(im2.channels, 3);
  EXPECT_EQ(im2.data, im.data);

  const JointStateData j{7, {0.1, 0.2, 0.3, 0.4}, {1, 2}, {}};
  const JointStateData j2 = round_trip(j);
  EXPECT_EQ(j2.position, j.position);
  EXPECT_EQ(j2.velocity, j.velocity);
  EXPECT_TRUE(j2.reference.empty());

  const PoseData p{9, {1, 2, 3}, {std::cos(0.3), 0, 0, std::sin(0.3)}};
  const PoseData p2 = round_trip(p);
  EXPECT_EQ(p2.position, p.position);
  EXPECT_EQ(p2.orientation.w, p.orientation.w);
  EXPECT_EQ(p2.orientation.z, p.orientation.z);

  const BaseStateData b{11, {1, 2, 3}, {4, 5, 6}, {0.1, 0.2, 0.3}, {7, 8, 9}, 5u};
  const BaseStateData b2 = round_trip(b);
  EXPECT_EQ(b2.p, b.p);
  EXPECT_EQ(b2.v, b.v);
  EXPECT_EQ(b2.eta, b.eta);
  EXPECT_EQ(b2.omega, b.omega);
  EXPECT_EQ(b2.flags, 5u);

  EePlanData plan{13, {}};
  for (int i = 0; i < 3; ++i)
    plan.waypoints.push_back({100LL * i, {0.1 * i, 0, 1}, {1, 0, 0, 0}, 0.02 * i});
  const EePlanData plan2 = round_trip(plan);
  ASSERT_EQ(plan2.waypoints.size(), 3u);
  EXPECT_EQ(plan2.waypoints[2].t_ns, 200);
  EXPECT_EQ(plan2.waypoints[2].position, plan.waypoints[2].position);
  EXPECT_EQ(plan2.waypoints[2].gripper_width, plan.waypoints[2].gripper_width);

  msgs::WholeBodyCommand cmd;
  cmd.stamp = Time{17};
  cmd.f = {1, -2, 3};
  cmd.tau = {0.1, 0.2, -0.3};
  cmd.q_ref = {0.5, 0.6, 0.7, 0.8};
  cmd.gripper_width = 0.04;
  const msgs::WholeBodyCommand cmd2 = from_plain(round_trip(to_plain(cmd)));
  EXPECT_EQ(cmd2.f, cmd.f);
  EXPECT_EQ(cmd2.tau, cmd.tau);
  EXPECT_EQ(cmd2.q_ref, cmd.q_ref);
  EXPECT_EQ(cmd2.gripper_width, cmd.gripper_width);
}

TEST(BagWire, OpenAndTopicRecordsRoundTrip) {
  std::vector<std::uint8_t> buf;
  wire::append_record(buf, wire::Kind::kOpen, wire::OpenRecord{"/tmp/x.bag", 1});
  wire::append_record(
      buf, wire::Kind::kTopic,
      wire::TopicRecord{3, wire::Payload::kBaseState, "/sim/ground_truth", "", "base_link"});
  wire::append_end(buf);
  const wire::RecordHeader h0 = wire::decode_header(buf.data(), 0);
  ASSERT_EQ(h0.kind, wire::Kind::kOpen);
  wire::Reader r0(buf.data() + 8, h0.length, "open");
  wire::OpenRecord o;
  wire::decode(r0, o);
  r0.finish();
  EXPECT_EQ(o.path, "/tmp/x.bag");
  EXPECT_EQ(o.compression, 1);
  const std::size_t at1 = 8 + h0.length;
  const wire::RecordHeader h1 = wire::decode_header(buf.data() + at1, 1);
  ASSERT_EQ(h1.kind, wire::Kind::kTopic);
  wire::Reader r1(buf.data() + at1 + 8, h1.length, "topic");
  wire::TopicRecord t;
  wire::decode(r1, t);
  r1.finish();
  EXPECT_EQ(t.id, 3u);
  EXPECT_EQ(t.payload, wire::Payload::kBaseState);
  EXPECT_EQ(t.topic, "/sim/ground_truth");
  EXPECT_EQ(t.tf_child, "base_link");
  const wire::RecordHeader h2 = wire::decode_header(buf.data() + at1 + 8 + h1.length, 2);
  EXPECT_EQ(h2.kind, wire::Kind::kEnd);
  EXPECT_EQ(h2.length, 0u);
}

TEST(BagWire, StaticTransformRoundTrips) {
  std::vector<std::uint8_t> buf;
  wire::append_record(buf, wire::Kind::kStatic,
                      TransformData{0, "base_link", "lidar_link", {0, 0, -0.12}, {0, 1, 0, 0}});
  const wire::RecordHeader h = wire::decode_header(buf.data(), 0);
  ASSERT_EQ(h.kind, wire::Kind::kStatic);
  wire::Reader r(buf.data() + wire::kHeaderSize, h.length, "static");
  TransformData x;
  wire::decode(r, x);
  r.finish();
  EXPECT_EQ(x.parent_frame, "base_link");
  EXPECT_EQ(x.child_frame, "lidar_link");
  EXPECT_EQ(x.translation[2], -0.12);
  EXPECT_EQ(x.rotation.x, 1.0);
  EXPECT_EQ(x.rotation.w, 0.0);
}

TEST(BagWire, MalformedRecordsAreNamedErrors) {
  std::uint8_t h[8] = {};
  std::uint32_t k = 9, l = 0;
  std::memcpy(h, &k, 4);
  std::memcpy(h + 4, &l, 4);
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode_header(h, 5); }),
              HasSubstr("record 5: unknown record kind 9"));
  k = 3;
  l = wire::kMaxRecord + 1;
  std::memcpy(h, &k, 4);
  std::memcpy(h + 4, &l, 4);
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode_header(h, 6); }),
              HasSubstr("is over the limit"));

  // A cloud whose point count promises more bytes than there are.
  std::vector<std::uint8_t> buf;
  wire::Writer w(buf);
  w.put(std::int64_t{0});
  w.put(0.1);
  w.put(std::uint64_t{1'000'000});
  buf.resize(buf.size() + 3 * wire::kPointSize);
  wire::Reader r(buf.data(), buf.size(), "record 8 (message on /sim/lidar)");
  CloudData c;
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode(r, c); }),
              HasSubstr("record 8 (message on /sim/lidar): points: 1000000 elements"));

  // A truncated IMU and one with bytes left over.
  std::vector<std::uint8_t> imu;
  wire::Writer wi(imu);
  wire::encode(wi, ImuData{});
  wire::Reader short_r(imu.data(), imu.size() - 1, "imu");
  ImuData d;
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode(short_r, d); }),
              HasSubstr("imu: truncated at linear_acceleration"));
  imu.push_back(0);
  wire::Reader long_r(imu.data(), imu.size(), "imu");
  wire::decode(long_r, d);
  EXPECT_THAT(error_of<wire::Error>([&] { long_r.finish(); }), HasSubstr("1 bytes left over"));

  // An unknown payload and compression.
  std::vector<std::uint8_t> t;
  wire::Writer wt(t);
  wt.put(std::uint32_t{1});
  wt.put(std::uint8_t{42});
  wire::Reader rt(t.data(), t.size(), "topic");
  wire::TopicRecord tr;
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode(rt, tr); }),
              HasSubstr("unknown payload 42"));
  std::vector<std::uint8_t> o;
  wire::Writer wo(o);
  wo.str("/x.bag");
  wo.put(std::uint8_t{7});
  wire::Reader ro(o.data(), o.size(), "open");
  wire::OpenRecord orec;
  EXPECT_THAT(error_of<wire::Error>([&] { wire::decode(ro, orec); }),
              HasSubstr("compression 7 is not"));
}

// The stream of one of each record and payload, as the hand-written
// encoders of each struct wrote it before the field lists replaced them:
// its length and FNV-1a 64 hash (little-endian machine, the stream's native
// order), measured with those encoders.
TEST(BagWire, StreamBytesAreThoseOfTheHandWrittenEncoders) {
  std::vector<std::uint8_t> b(std::begin(wire::kMagic), std::end(wire::kMagic));
  wire::append_record(b, wire::Kind::kOpen, wire::OpenRecord{"/tmp/x.bag", 2});
  wire::append_record(b, wire::Kind::kTopic,
                      wire::TopicRecord{3, wire::Payload::kBaseState, "/a", "/b", "base"});
  wire::append_record(b, wire::Kind::kStatic,
                      TransformData{5, "base_link", "lidar", {1, 2, 3}, {0.5, 0.5, 0.5, 0.5}});
  wire::append_message(b, 1, ImuData{11, {1, 2, 3}, {4, 5, 6}});
  CloudData c;
  c.stamp_ns = 7;
  c.duration = 0.1;
  for (int i = 0; i < 50; ++i)
    c.points.push_back(
        {0.5f * i, -1.f * i, 2.f, 3.f * i, 1e-3f * i, static_cast<std::uint8_t>(i % 7)});
  c.time_field = "t";  // not on the wire
  c.dropped_points = 4;
  wire::append_message(b, 2, c);
  ImageData im;
  im.stamp_ns = 9;
  im.width = 3;
  im.height = 2;
  im.channels = 1;
  im.data = {1, 2, 3, 4, 5, 6};
  wire::append_message(b, 3, im);
  wire::append_message(b, 4, JointStateData{13, {0.1, 0.2}, {}, {0.3}});
  wire::append_message(b, 5, PoseData{15, {1, 2, 3}, {0.1, 0.2, 0.3, 0.4}});
  wire::append_message(
      b, 6, BaseStateData{17, {1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {10, 11, 12}, 0xdeadbeef});
  EePlanData e{19, {}};
  for (int i = 0; i < 4; ++i)
    e.waypoints.push_back({100LL * i, {0.1 * i, 0.2, 0.3}, {1, 0, 0, 0}, 0.01 * i});
  wire::append_message(b, 7, e);
  wire::append_message(b, 8,
                       WholeBodyCommandData{21, {1, 2, 3}, {4, 5, 6}, {0.5, 0.6, 0.7, 0.8}, 0.04});
  wire::append_end(b);
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const std::uint8_t x : b) {
    h ^= x;
    h *= 0x100000001b3ull;
  }
  EXPECT_EQ(b.size(), 2062u);
  EXPECT_EQ(h, 0xc927a679433a4c44ull);
}

template <class D>
std::vector<std::string> mirror_names() {
  std::vector<std::string> n;
  const D d{};
  fields(d, [&](const char* name, const auto&, auto&&...) { n.emplace_back(name); });
  return n;
}
template <class T>
std::vector<std::string> sdk_names() {
  std::vector<std::string> n;
  for (const FieldDesc& f : field_table<T>()) n.emplace_back(f.name);
  return n;
}

// Each mirror lists the fields of its amflow message, in order, by the same
// names: a field added to an amflow message and not to its mirror fails here.
TEST(BagWire, MirrorFieldListsNameTheFieldsOfTheirMessages) {
  EXPECT_EQ(mirror_names<ImuData>(), sdk_names<msgs::Imu>());
  EXPECT_EQ(mirror_names<CloudPoint>(), sdk_names<msgs::Point>());
  EXPECT_EQ(mirror_names<CloudData>(), sdk_names<msgs::PointCloud>());
  EXPECT_EQ(mirror_names<ImageData>(), sdk_names<msgs::Image>());
  EXPECT_EQ(mirror_names<JointStateData>(), sdk_names<msgs::JointState>());
  EXPECT_EQ(mirror_names<PoseData>(), sdk_names<msgs::Pose>());
  EXPECT_EQ(mirror_names<BaseStateData>(), sdk_names<msgs::BaseState>());
  EXPECT_EQ(mirror_names<EeWaypointData>(), sdk_names<msgs::EeWaypoint>());
  EXPECT_EQ(mirror_names<EePlanData>(), sdk_names<msgs::EePlan>());
  EXPECT_EQ(mirror_names<WholeBodyCommandData>(), sdk_names<msgs::WholeBodyCommand>());
}

}  // namespace
}  // namespace amflow::ros_bridge
