// ROS 2 messages and the MCAP recorder: CDR bytes against hand-computed
// ones (alignment), schema texts, image encodings, and a recording of
// hand-made frames read back by tests/mcap_support.hpp (topics, counts, TF
// tree, the optical frame's rotation). The official Python reader checks a
// real run: tests/mcap_python_test.sh.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "sensorcl/sensors/mcap_recorder.hpp"
#include "sensorcl/sensors/ros2_messages.hpp"
#include "tests/mcap_support.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

// Hand-written little-endian bytes: no automatic alignment, pads are explicit.
struct Expect {
  std::vector<uint8_t> b{0x00, 0x01, 0x00, 0x00};
  size_t at() const { return b.size() - 4; }  // CDR offset
  Expect& u8(uint8_t v) { return b.push_back(v), *this; }
  Expect& pad(size_t n) { return b.insert(b.end(), n, 0), *this; }
  template <class T>
  Expect& le(T v) {
    uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof v);
    b.insert(b.end(), raw, raw + sizeof v);
    return *this;
  }
  Expect& cstr(const std::string& s) {
    le<uint32_t>(uint32_t(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    return u8(0);
  }
};

// A minimal CDR reader for the recorder's TF messages.
struct CdrRead {
  const std::vector<uint8_t>& b;
  size_t at = 4;
  void align(size_t n) {
    while ((at - 4) % n) ++at;
  }
  template <class T>
  T get() {
    align(sizeof(T));
    REQUIRE(at + sizeof(T) <= b.size());
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = get<uint32_t>();
    REQUIRE(n >= 1);
    std::string s(reinterpret_cast<const char*>(b.data() + at), n - 1);
    at += n;
    return s;
  }
};

struct Tf {
  std::string parent, child;
  Eigen::Vector3d t;
  Eigen::Quaterniond q;
  int32_t sec;
  uint32_t nanosec;
};
std::vector<Tf> read_tf(const std::vector<uint8_t>& b) {
  CdrRead r{b};
  std::vector<Tf> out(r.get<uint32_t>());
  for (Tf& tf : out) {
    tf.sec = r.get<int32_t>();
    tf.nanosec = r.get<uint32_t>();
    tf.parent = r.str();
    tf.child = r.str();
    tf.t.x() = r.get<double>(), tf.t.y() = r.get<double>(), tf.t.z() = r.get<double>();
    const double x = r.get<double>(), y = r.get<double>(), z = r.get<double>(), w = r.get<double>();
    tf.q = Eigen::Quaterniond(w, x, y, z);
  }
  CHECK(r.at == b.size());
  return out;
}

// A lidar frame of two records: one valid, one not.
Frame lidar_frame() {
  Frame f;
  f.sensor_name = "lidar";
  f.frame_id = "lidar";
  f.start = 0.000000005;
  f.end = 0.1;
  f.available = 0.1;
  const float nan = std::nanf("");
  f.channels.push_back(Channel("points", 2, 1, 8,
                               std::vector<float>{1.5f, -2.0f, 0.25f, 0.5f, 3, 0.01f, 1, 1,  //
                                                  nan, nan, nan, 0, 0, 0, 0, 0},
                               "m,m,m,1,1,s,1,1"));
  return f;
}

}  // namespace

TEST_CASE("ros2 messages: a Header's CDR bytes are the hand-computed ones") {
  const std::vector<uint8_t> got = ros2::header_message({{1, 2}, "ab"});
  const std::vector<uint8_t> want = {0x00, 0x01, 0x00, 0x00, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 'a', 'b', 0};
  CHECK(got == want);
  CHECK(ros2::to_nanoseconds(1.5) == 1500000000u);
  CHECK(ros2::to_nanoseconds(0.1) == 100000000u);  // llround: not truncated to 99999999
  CHECK(ros2::to_time(3000000007u).sec == 3);
  CHECK(ros2::to_time(3000000007u).nanosec == 7);
  CHECK_THROWS_AS(ros2::to_nanoseconds(-1e-3), Error);
  CHECK_THROWS_AS(ros2::to_nanoseconds(NAN), Error);
}

TEST_CASE("ros2 messages: a PointCloud2's CDR bytes are the hand-computed ones (alignment)") {
  const Frame f = lidar_frame();
  const ros2::Header h = ros2::frame_header(f);
  CHECK(h.stamp.sec == 0);
  CHECK(h.stamp.nanosec == 5);
  CHECK(h.frame_id == "lidar");
  const std::vector<uint8_t> got = ros2::point_cloud2_message(f, {{0, 5}, "l"});

  Expect e;
  e.le<int32_t>(0).le<uint32_t>(5).cstr("l");  // header: 0 .. 14
  e.pad(2);                                    // 14 -> 16
  CHECK(e.at() == 16);
  e.le<uint32_t>(1).le<uint32_t>(1);  // height, width
  e.le<uint32_t>(9);                  // 9 fields, from 28
  // name, pad to 4, offset, datatype, pad 3, count
  auto field = [&](const char* name, size_t name_pad, uint32_t offset, uint8_t type) {
    e.cstr(name).pad(name_pad).le<uint32_t>(offset).u8(type).pad(3).le<uint32_t>(1);
  };
  field("x", 2, 0, 7);  // 28 .. 48
  field("y", 2, 4, 7);
  field("z", 2, 8, 7);
  CHECK(e.at() == 88);
  field("intensity", 2, 12, 7);  // 88: len, 92: 10 bytes -> 102, pad 2
  field("ring", 3, 16, 4);       // 116: 120 + 5 -> 125, pad 3
  field("time", 3, 18, 7);       // 140
  field("return", 1, 22, 4);     // 164: 168 + 7 -> 175, pad 1
  field("instance", 3, 24, 6);   // 188: 192 + 9 -> 201, pad 3
  field("class", 2, 28, 6);      // 216: 220 + 6 -> 226, pad 2
  CHECK(e.at() == 240);
  e.u8(0).pad(3);                          // is_bigendian, 240; pad to 244
  e.le<uint32_t>(32).le<uint32_t>(32);     // point_step, row_step
  e.le<uint32_t>(32);                      // data length
  e.le<float>(1.5f).le<float>(-2.0f).le<float>(0.25f).le<float>(0.5f);  // x y z intensity
  e.le<uint16_t>(3).le<float>(0.01f).le<uint16_t>(1);                   // ring 16, time 18, return 22
  e.le<uint32_t>(kNoId).le<uint32_t>(kNoId);                             // instance, class
  e.u8(1);                                                               // is_dense
  CHECK(e.at() == 289);
  CHECK(got == e.b);
}

TEST_CASE("ros2 messages: a NavSatFix aligns its float64s to 8 after the 4-byte header") {
  Frame f;
  f.sensor_name = "gps";
  f.channels.push_back(Channel("latitude", 1, 1, 1, std::vector<double>{42.5}, "deg"));
  f.channels.push_back(Channel("longitude", 1, 1, 1, std::vector<double>{-71.25}, "deg"));
  f.channels.push_back(Channel("altitude", 1, 1, 1, std::vector<double>{10.0}, "m"));
  NoiseParams noise;
  noise.noise_stddev = {0.5, 0.5, 2};
  const ros2::NavSatCovariance cov = ros2::gps_covariance(noise);
  CHECK(cov.type == 2);
  CHECK(cov.values[0] == 0.25);
  CHECK(cov.values[8] == 4);
  CHECK(ros2::gps_covariance(NoiseParams{}).type == 0);
  noise.markov_time = 10, noise.markov_stddev = {1, 1, 1};
  CHECK(ros2::gps_covariance(noise).type == 1);
  CHECK(ros2::gps_covariance(noise).values[0] == 1.25);

  Expect e;
  e.le<int32_t>(0).le<uint32_t>(0).cstr("g");  // 0 .. 14
  e.u8(0);                                     // status at 14
  e.pad(1).le<uint16_t>(1);                    // service at 16
  e.pad(6);                                    // 18 -> 24
  e.le<double>(42.5).le<double>(-71.25).le<double>(10.0);
  for (int i = 0; i < 9; ++i) e.le<double>(cov.values[i]);
  e.u8(2);
  CHECK(ros2::nav_sat_fix_message(f, {{0, 0}, "g"}, cov) == e.b);
}

TEST_CASE("ros2 messages: schemas are rosbag2's concatenated definitions") {
  const ros2::Ros2Schema& pc = ros2::ros2_schema(ros2::Ros2Type::PointCloud2);
  CHECK(pc.name == "sensor_msgs/msg/PointCloud2");
  const std::string sep = "\n" + std::string(80, '=') + "\nMSG: ";
  CHECK(pc.text.rfind("std_msgs/Header header\nuint32 height\n", 0) == 0);
  CHECK(pc.text.find(sep + "std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n") != std::string::npos);
  CHECK(pc.text.find(sep + "builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n") != std::string::npos);
  CHECK(pc.text.find(sep + "sensor_msgs/PointField\n") != std::string::npos);
  const ros2::Ros2Schema& tf = ros2::ros2_schema(ros2::Ros2Type::TFMessage);
  CHECK(tf.name == "tf2_msgs/msg/TFMessage");
  for (const char* dep : {"geometry_msgs/TransformStamped", "geometry_msgs/Transform", "geometry_msgs/Vector3",
                          "geometry_msgs/Quaternion", "std_msgs/Header", "builtin_interfaces/Time"})
    CHECK_MESSAGE(tf.text.find(sep + dep + "\n") != std::string::npos, dep);
  CHECK(ros2::ros2_schema(ros2::Ros2Type::CameraInfo).text.find(sep + "sensor_msgs/RegionOfInterest\n") !=
        std::string::npos);
  CHECK(ros2::ros2_schema(ros2::Ros2Type::NavSatFix).text.find(sep + "sensor_msgs/NavSatStatus\n") !=
        std::string::npos);
}

TEST_CASE("ros2 messages: image encodings of the camera channels; alpha dropped") {
  const Channel rgba("rgba8", 2, 1, 4, std::vector<uint8_t>{1, 2, 3, 255, 4, 5, 6, 255});
  CHECK(ros2::image_encoding(rgba) == "rgb8");
  CHECK(ros2::image_encoding(Channel("g", 2, 1, 1, std::vector<uint8_t>{1, 2})) == "mono8");
  CHECK(ros2::image_encoding(Channel("range", 2, 1, 1, std::vector<float>{1, INFINITY})) == "32FC1");
  CHECK(ros2::image_encoding(Channel("d", 2, 1, 1, std::vector<uint16_t>{1, 2})) == "mono16");
  CHECK(!ros2::image_encoding(Channel("color", 2, 1, 3, std::vector<float>(6))));
  CHECK(!ros2::image_encoding(Channel("instance", 2, 1, 1, std::vector<uint32_t>(2))));
  CHECK_THROWS_AS(ros2::image_message(Channel("normal", 2, 1, 3, std::vector<float>(6)), {}), Error);

  Expect e;
  e.le<int32_t>(0).le<uint32_t>(0).cstr("c");  // 0 .. 14
  e.pad(2).le<uint32_t>(1).le<uint32_t>(2);    // height, width
  e.cstr("rgb8");                              // 24: 28 + 5 -> 33
  e.u8(0);                                     // is_bigendian at 33
  e.pad(2).le<uint32_t>(6);                    // step at 36
  e.le<uint32_t>(6).u8(1).u8(2).u8(3).u8(4).u8(5).u8(6);
  CHECK(ros2::image_message(rgba, {{0, 0}, "c"}) == e.b);

  // PNG and JPEG payloads start with their signatures.
  const std::vector<uint8_t> png = ros2::encode_image(rgba, ros2::ImageFormat::Png);
  REQUIRE(png.size() > 8);
  CHECK(png[1] == 'P');
  CHECK(png[2] == 'N');
  const std::vector<uint8_t> jpeg = ros2::encode_image(rgba, ros2::ImageFormat::Jpeg, 80);
  REQUIRE(jpeg.size() > 2);
  CHECK(jpeg[0] == 0xFF);
  CHECK(jpeg[1] == 0xD8);
  CHECK_THROWS_AS(ros2::encode_image(Channel("range", 2, 1, 1, std::vector<float>(2)), ros2::ImageFormat::Png), Error);
}

TEST_CASE("mcap recorder: topics, counts, stamps and the TF tree of hand-made frames") {
  test::TempDir dir("mcap");
  const fs::path path = dir / "run.mcap";
  Pose mount;
  mount.position = {1, 0, 2};
  auto lidar = std::make_shared<Lidar>("lidar", Mount{0, mount}, SensorTiming{.rate = 10, .window = 0.1}, vlp16());
  CameraParams cp;
  cp.width = 4, cp.height = 2;
  auto camera = std::make_shared<Camera>("front", Mount{0, mount}, SensorTiming{.rate = 10}, cp);
  camera->set_frame_id("front_link");
  auto depth = std::make_shared<DepthCamera>("depth", Mount{0, {}}, SensorTiming{.rate = 10},
                                             DepthCameraParams{.width = 4, .height = 2});
  auto gps = std::make_shared<Gps>("gps", Mount{0, {}}, SensorTiming{.rate = 10});
  auto imu = std::make_shared<Imu>("imu", Mount{0, {}}, SensorTiming{.rate = 100});
  auto mag = std::make_shared<Magnetometer>("mag", Mount{0, {}}, SensorTiming{.rate = 10});
  {
    McapRecorder rec(path);
    for (const Sensor* s : std::initializer_list<const Sensor*>{lidar.get(), camera.get(), depth.get(), gps.get(),
                                                                imu.get(), mag.get()})
      rec.add_sensor(*s, "base_link");
    CHECK_THROWS_AS(rec.add_sensor(*gps, "base_link"), Error);  // twice

    Pose body;
    body.position = {5, 6, 0};
    rec.record_tf(0.0, {{"base_link", body}});
    CHECK_THROWS_AS(rec.add_sensor(*std::make_shared<Gps>("late", Mount{0, {}}, SensorTiming{.rate = 10}), "b"),
                    Error);
    rec.record(lidar_frame());

    Frame cam;
    cam.sensor_name = "front";
    cam.frame_id = "front_link";
    cam.start = 0.1, cam.end = 0.1, cam.available = 0.125;
    cam.channels.push_back(Channel("color", 4, 2, 3, std::vector<float>(24, 0.5f)));
    cam.channels.push_back(Channel("depth", 4, 2, 1, std::vector<float>(8, 3.0f)));
    cam.channels.push_back(Channel("normal", 4, 2, 3, std::vector<float>(24)));
    cam.channels.push_back(Channel("instance", 4, 2, 1, std::vector<uint32_t>(8)));
    cam.channels.push_back(Channel("rgba8", 4, 2, 4, std::vector<uint8_t>(32, 9)));
    rec.record(cam);
    cam.sequence = 1;
    rec.record(cam);

    Frame d;
    d.sensor_name = "depth";
    d.frame_id = "depth";
    d.channels.push_back(Channel("range", 4, 2, 1, std::vector<float>(8, 2.0f)));
    rec.record(d);

    Frame g;
    g.sensor_name = "gps";
    for (const char* c : {"latitude", "longitude", "altitude", "time"})
      g.channels.push_back(Channel(c, 1, 1, 1, std::vector<double>{1.0}));
    rec.record(g);
    Frame i;
    i.sensor_name = "imu";
    i.channels.push_back(Channel("gyro", 1, 1, 3, std::vector<float>{0, 0, 1}));
    i.channels.push_back(Channel("accel", 1, 1, 3, std::vector<float>{0, 0, 9.81f}));
    rec.record(i);
    Frame m;
    m.sensor_name = "mag";
    m.channels.push_back(Channel("field", 1, 1, 3, std::vector<float>{2e-5f, 0, -4e-5f}));
    rec.record(m);

    Frame unknown;
    unknown.sensor_name = "nobody";
    CHECK_THROWS_AS(rec.record(unknown), Error);

    const std::map<std::string, uint64_t> counts = rec.message_counts();
    const std::map<std::string, uint64_t> want = {
        {"/tf_static", 1}, {"/tf", 1},      {"/lidar", 1}, {"/front", 2},    {"/front/depth", 2},
        {"/front/camera_info", 2}, {"/depth", 1}, {"/depth/camera_info", 1}, {"/gps", 1}, {"/imu", 1}, {"/mag", 1}};
    CHECK(counts == want);
    rec.close();
  }

  const mcap_test::File f = mcap_test::read(path);
  CHECK(f.profile == "ros2");
  std::map<std::string, uint16_t> by_topic;
  for (const auto& [id, topic] : f.topics) by_topic[topic] = id;
  REQUIRE(by_topic.count("/tf_static"));
  CHECK(f.channel_metadata.at(by_topic["/tf_static"]).at("offered_qos_profiles").find("durability: 1") !=
        std::string::npos);
  CHECK(f.channel_metadata.at(by_topic["/tf"]).at("offered_qos_profiles").find("durability: 2") != std::string::npos);
  CHECK(f.schemas.at(f.channel_schema.at(by_topic["/front"])).first == "sensor_msgs/msg/Image");
  CHECK(f.schemas.at(f.channel_schema.at(by_topic["/lidar"])).first == "sensor_msgs/msg/PointCloud2");
  CHECK(f.schemas.at(f.channel_schema.at(by_topic["/gps"])).first == "sensor_msgs/msg/NavSatFix");

  std::map<std::string, Tf> tree;  // child -> transform
  for (const auto& msg : f.messages) {
    if (msg.channel == by_topic["/lidar"]) {
      CHECK(msg.log_time == 100000000u);  // available
      CdrRead r{msg.data};
      CHECK(r.get<int32_t>() == 0);
      CHECK(r.get<uint32_t>() == 5);  // stamp: start
    }
    if (msg.channel == by_topic["/front"]) {
      CHECK(msg.log_time == 125000000u);
      CdrRead r{msg.data};
      r.get<int32_t>(), r.get<uint32_t>();
      CHECK(r.str() == "front_link_optical");
    }
    if (msg.channel != by_topic["/tf_static"] && msg.channel != by_topic["/tf"]) continue;
    for (const Tf& t : read_tf(msg.data)) tree[t.child] = t;
  }
  // Every sensor frame, and the optical ones, connect to world.
  for (const char* frame : {"lidar", "front_link", "front_link_optical", "depth", "depth_optical", "gps", "imu", "mag"}) {
    CAPTURE(frame);
    std::string at = frame;
    int hops = 0;
    while (at != "world" && tree.count(at) && hops < 10) at = tree[at].parent, ++hops;
    CHECK(at == "world");
  }
  CHECK(tree["base_link"].t.isApprox(Eigen::Vector3d(5, 6, 0)));
  CHECK(tree["front_link"].parent == "base_link");
  CHECK(tree["front_link"].t.isApprox(Eigen::Vector3d(1, 0, 2)));
  // The optical frame: z forward (the camera's +x), x right (-y), y down (-z).
  const Tf& optical = tree["front_link_optical"];
  CHECK(optical.parent == "front_link");
  CHECK((optical.q * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  CHECK((optical.q * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  CHECK((optical.q * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
  CHECK(optical.q.w() == doctest::Approx(0.5));
  CHECK(optical.q.x() == doctest::Approx(-0.5));
  CHECK(optical.q.y() == doctest::Approx(0.5));
  CHECK(optical.q.z() == doctest::Approx(-0.5));
  CHECK(optical.t.norm() == 0);
}

TEST_CASE("mcap recorder: PNG / JPEG images go to <topic>/compressed, float images stay raw") {
  test::TempDir dir("mcap");
  CameraParams cp;
  cp.width = 4, cp.height = 2;
  auto camera = std::make_shared<Camera>("cam", Mount{0, {}}, SensorTiming{.rate = 10}, cp);
  for (const auto format : {ros2::ImageFormat::Png, ros2::ImageFormat::Jpeg}) {
    McapRecorder rec(dir / "c.mcap", {.compression = "zstd", .image_format = format});
    rec.add_sensor(*camera, "base");
    Frame cam;
    cam.sensor_name = "cam";
    cam.channels.push_back(Channel("rgba8", 4, 2, 4, std::vector<uint8_t>(32, 9)));
    cam.channels.push_back(Channel("depth", 4, 2, 1, std::vector<float>(8, 3.0f)));
    rec.record(cam);
    rec.close();
    const auto counts = rec.message_counts();
    CHECK(counts.at("/cam/compressed") == 1);
    CHECK(counts.at("/cam/depth") == 1);
    const mcap_test::File f = mcap_test::read(dir / "c.mcap");
    for (const auto& [id, topic] : f.topics)
      if (topic == "/cam/compressed")
        CHECK(f.schemas.at(f.channel_schema.at(id)).first == "sensor_msgs/msg/CompressedImage");
  }
}
