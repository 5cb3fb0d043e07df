// The bounded engine (issue 11 item 1): a spooled stream gives back every field of every kind bit for bit, crops and
// frees like a held one; PoseInterpolator equals interpolate_pose's binary search; a spooled scenario has the held
// one's samples and leaves no spool folder behind; PairFile's metrics are PairVector's; and the program's peak
// resident memory does not grow with the flight (a 60 s and a 600 s flight, each in a child process).
#include "test_support.hpp"

#include "stream_spool.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/engine/trajectory_metrics.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

// ---- bitwise comparison of samples, field by field (independent of the spool's encoder) ----

template <typename A>
bool same_bits(const A& a, const A& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
template <typename Derived>
bool same_matrix(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.derived().data(), b.derived().data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

bool same(const ImuSample& a, const ImuSample& b) {
  return a.t == b.t && same_matrix(a.gyro, b.gyro) && same_matrix(a.accel, b.accel);
}
bool same(const PoseSample& a, const PoseSample& b) {
  return a.t == b.t && same_matrix(a.C_bw, b.C_bw) && same_matrix(a.p_w, b.p_w) && same_matrix(a.v_w, b.v_w) &&
         same_matrix(a.omega_b, b.omega_b) && same_matrix(a.f_b, b.f_b) && same_matrix(a.bias_gyro, b.bias_gyro) &&
         same_matrix(a.bias_accel, b.bias_accel) && a.flags == b.flags;
}
bool same(const CrossLightObservation& a, const CrossLightObservation& b) {
  return a.t == b.t && same_matrix(a.p0_px, b.p0_px) && same_matrix(a.p1_px, b.p1_px) &&
         same_matrix(a.p2_px, b.p2_px) && same_matrix(a.origin_px, b.origin_px) && a.track == b.track;
}
bool same(const SlvMeasurement& a, const SlvMeasurement& b) {
  return a.t == b.t && a.track == b.track && same_matrix(a.R_oc, b.R_oc) && same_matrix(a.T_oc, b.T_oc) &&
         same_bits(a.height, b.height) && a.has_relative == b.has_relative && a.t_prev == b.t_prev &&
         same_matrix(a.R_rel_b, b.R_rel_b) && same_matrix(a.d_b, b.d_b) && same_bits(a.height_prev, b.height_prev) &&
         a.has_observation == b.has_observation && same(a.observation, b.observation);
}
bool same(const VectorMeasurement& a, const VectorMeasurement& b) {
  return a.t == b.t && same_matrix(a.z, b.z) && same_matrix(a.R, b.R);
}
bool same(const GrayImage& a, const GrayImage& b) {
  return a.t == b.t && a.width == b.width && a.height == b.height && a.stride == b.stride && a.pixels == b.pixels;
}
bool same(const FeatureTruth& a, const FeatureTruth& b) {
  return a.t == b.t && a.segment == b.segment && a.x_sign == b.x_sign && same_matrix(a.node_w, b.node_w) &&
         same_bits(a.direction, b.direction) && a.track == b.track;
}
bool same(const FloorFeatures& a, const FloorFeatures& b) {
  if (a.t != b.t || a.has_centre != b.has_centre || !same_matrix(a.centre_px, b.centre_px) ||
      a.nodes_px.size() != b.nodes_px.size() || a.crossings.size() != b.crossings.size())
    return false;
  for (std::size_t i = 0; i < a.nodes_px.size(); ++i)
    if (!same_matrix(a.nodes_px[i], b.nodes_px[i])) return false;
  for (std::size_t i = 0; i < a.crossings.size(); ++i)
    if (!same_matrix(a.crossings[i].px, b.crossings[i].px) || a.crossings[i].laser != b.crossings[i].laser) return false;
  return true;
}
bool same(const Sample& a, const Sample& b) {
  if (a.index() != b.index()) return false;
  return std::visit([&](const auto& x) { return same(x, std::get<std::decay_t<decltype(x)>>(b)); }, a);
}

/// Sample k of kind `kind`, every field set to a value of its own (irrational doubles: every bit counts).
Sample sample_of(SampleKind kind, int k) {
  const Timestamp t = 1000 * (k + 1) + 7;
  const double u = std::sqrt(2.0 + k);
  auto v3 = [&](double o) { return Vec3(u + o, -u * o, u / (o + 3.0)); };
  auto m3 = [&](double o) { return Mat3(so3_exp(v3(o) * 0.1)); };
  auto v2 = [&](double o) { return Vec2(u * o + 0.25, -u - o); };
  switch (kind) {
    case SampleKind::kImu: return ImuSample{t, v3(1), v3(2)};
    case SampleKind::kPose: {
      PoseSample p;
      p.t = t;
      p.C_bw = m3(1);
      p.p_w = v3(2);
      p.v_w = v3(3);
      p.omega_b = v3(4);
      p.f_b = v3(5);
      p.bias_gyro = v3(6);
      p.bias_accel = v3(7);
      p.flags = static_cast<std::uint32_t>(5 + k);
      return p;
    }
    case SampleKind::kCrossLight: return CrossLightObservation{t, v2(1), v2(2), v2(3), v2(4), static_cast<TrackId>(9 + k)};
    case SampleKind::kSlv: {
      SlvMeasurement m;
      m.t = t;
      m.track = static_cast<TrackId>(3 + k);
      m.R_oc = m3(1);
      m.T_oc = v3(2);
      m.height = u * 1.5;
      m.has_relative = k % 2 == 0;
      m.t_prev = t - 100;
      m.R_rel_b = m3(3);
      m.d_b = v3(4);
      m.height_prev = u * 1.25;
      m.has_observation = true;
      m.observation = std::get<CrossLightObservation>(sample_of(SampleKind::kCrossLight, k + 5));
      return m;
    }
    case SampleKind::kVector: {
      VectorMeasurement m;
      m.t = t;
      m.z = VectorMeasurement::Vector::Constant(2 + k % 4, u);
      m.R = VectorMeasurement::Matrix::Constant(2 + k % 4, 2 + k % 4, u / 3.0);
      return m;
    }
    case SampleKind::kImage: {
      GrayImage g;
      g.t = t;
      g.width = 7 + k;
      g.height = 5;
      g.stride = 8 + k;
      g.pixels.resize(static_cast<std::size_t>(g.stride * g.height));
      for (std::size_t i = 0; i < g.pixels.size(); ++i) g.pixels[i] = static_cast<std::uint8_t>(i * 37 + k);
      return g;
    }
    case SampleKind::kFeatureTruth:
      return FeatureTruth{t, SegmentId{1, -3 - k, 4 + k}, -1, v2(1), u, static_cast<TrackId>(11 + k)};
    case SampleKind::kFloorFeatures: {
      FloorFeatures f;
      f.t = t;
      f.has_centre = k != 1;
      f.centre_px = v2(1);
      for (int i = 0; i < k + 1; ++i) f.nodes_px.push_back(v2(2 + i));
      for (int i = 0; i < 2 * k; ++i) f.crossings.push_back({v2(10 + i), i % 2});
      return f;
    }
  }
  return ImuSample{};
}

constexpr int kKinds = static_cast<int>(std::variant_size_v<Sample>);

TEST(BoundedStreams, EverySampleKindComesBackFromTheSpoolBitForBit) {
  const auto folder = std::make_shared<const SpoolFolder>();
  for (int kind = 0; kind < kKinds; ++kind) {
    const SampleKind k = static_cast<SampleKind>(kind);
    Stream held(k), spooled(k);
    spooled.spool = make_spool(folder, "kind" + std::to_string(kind));
    for (int i = 0; i < 4; ++i) {
      held.push(sample_of(k, i));
      spooled.push(sample_of(k, i));
    }
    spooled.seal();
    ASSERT_EQ(spooled.size(), 4u);
    EXPECT_EQ(spooled.first_time(), held.first_time());
    EXPECT_EQ(spooled.last_time(), held.last_time());
    EXPECT_TRUE(spooled.samples.index() == held.samples.index());
    EXPECT_THROW(spooled.time(0), std::logic_error);  // a spooled stream is no vector
    StreamReader a(held), b(spooled);
    int n = 0;
    for (; !a.done() && !b.done(); a.next(), b.next(), ++n) {
      EXPECT_TRUE(same(a.sample(), b.sample())) << kind_name(k) << " sample " << n;
      EXPECT_TRUE(same(b.sample(), sample_of(k, n))) << kind_name(k) << " sample " << n;
    }
    EXPECT_EQ(n, 4);
    EXPECT_TRUE(a.done() && b.done());
    b.rewind();  // a reader read again from the start
    EXPECT_TRUE(same(b.sample(), sample_of(k, 0))) << kind_name(k);
  }
}

TEST(BoundedStreams, ASpooledStreamCropsAndFreesLikeAHeldOne) {
  const auto folder = std::make_shared<const SpoolFolder>();
  Stream held(SampleKind::kPose), spooled(SampleKind::kPose);
  spooled.spool = make_spool(folder, "poses");
  for (int i = 0; i < 10; ++i) {
    held.push(sample_of(SampleKind::kPose, i));
    spooled.push(sample_of(SampleKind::kPose, i));
  }
  const std::string path = spooled.spool->path();
  ASSERT_TRUE(fs::exists(path));
  const Timestamp t_max = held.poses()[5].t + 1;  // keeps samples 0..5
  held.crop_after(t_max);
  spooled.crop_after(t_max);
  EXPECT_EQ(held.size(), 6u);
  EXPECT_EQ(spooled.size(), 6u);
  EXPECT_EQ(spooled.last_time(), held.last_time());
  std::size_t n = 0;
  for (StreamReader r(spooled); !r.done(); r.next()) ++n;
  EXPECT_EQ(n, 6u);
  spooled.release();
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(spooled.size(), 0u);
  EXPECT_EQ(spooled.recorded(), 6u);
}

// StreamReader's buffer holds 64 KiB (runner.hpp): records that straddle its end, and images larger than it (the
// buffer grows to them), come back bit for bit, also after a rewind from the middle.
constexpr std::size_t kReaderBuffer = std::size_t{1} << 16;

GrayImage image_of(int k, int width, int height) {
  GrayImage g;
  g.t = 1000 * (k + 1);
  g.width = width;
  g.stride = width;
  g.height = height;
  g.pixels.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (std::size_t i = 0; i < g.pixels.size(); ++i) g.pixels[i] = static_cast<std::uint8_t>(i * 131 + 7 * k);
  return g;
}

void expect_same_stream(const Stream& held, const Stream& spooled, const std::string& what) {
  ASSERT_EQ(held.size(), spooled.size()) << what;
  StreamReader a(held), b(spooled);
  std::size_t n = 0;
  for (; n < held.size() * 3 / 5; a.next(), b.next(), ++n) ASSERT_TRUE(same(a.sample(), b.sample())) << what << " " << n;
  b.rewind();  // from the middle: the buffer holds a later part of the file
  a.rewind();
  for (n = 0; !a.done(); a.next(), b.next(), ++n) {
    ASSERT_FALSE(b.done()) << what << " " << n;
    ASSERT_TRUE(same(a.sample(), b.sample())) << what << " " << n;
  }
  EXPECT_TRUE(b.done()) << what;
  EXPECT_EQ(n, held.size()) << what;
}

TEST(BoundedStreams, RecordsAcrossTheReadersBufferComeBackBitForBit) {
  const auto folder = std::make_shared<const SpoolFolder>();
  Stream held(SampleKind::kPose), spooled(SampleKind::kPose);
  spooled.spool = make_spool(folder, "poses");
  for (int i = 0; i < 1000; ++i) {
    held.push(sample_of(SampleKind::kPose, i));
    spooled.push(sample_of(SampleKind::kPose, i));
  }
  spooled.seal();
  // The records' size does not divide the buffer's: some record straddles its end (e.g. the one holding byte 65536).
  const std::size_t record = fs::file_size(spooled.spool->path()) / 1000;
  ASSERT_EQ(fs::file_size(spooled.spool->path()), 1000 * record);
  ASSERT_NE(kReaderBuffer % record, 0u);
  expect_same_stream(held, spooled, "poses");

  // Images of 1 B to 200 KiB: larger than the buffer, smaller, and one whose record fills it exactly (its 4-byte
  // length, 28 bytes of t, width, height, stride and size, then the pixels).
  Stream held_images(SampleKind::kImage), spooled_images(SampleKind::kImage);
  spooled_images.spool = make_spool(folder, "images");
  const int sizes[][2] = {{3, 1}, {320, 320}, {10, 7}, {256, 280}, {1, 1}, {640, 320}, {1, static_cast<int>(kReaderBuffer) - 32},
                          {100, 100}, {2, 2}, {4096, 16}, {5, 3}};
  int k = 0;
  for (const auto& wh : sizes) {
    for (int repeat = 0; repeat < 2; ++repeat, ++k) {
      held_images.push(image_of(k, wh[0], wh[1]));
      spooled_images.push(image_of(k, wh[0], wh[1]));
    }
  }
  spooled_images.seal();
  expect_same_stream(held_images, spooled_images, "images");
}

/// The message of the RuntimeError that reading `s` to its end throws ("" when none).
std::string read_error(const Stream& s) {
  try {
    for (StreamReader r(s); !r.done(); r.next()) {
    }
  } catch (const RuntimeError& e) {
    return e.what();
  }
  return "";
}

TEST(BoundedStreams, ATruncatedOrCorruptSpoolFileIsAnErrorNamingItAndTheSample) {
  const auto folder = std::make_shared<const SpoolFolder>();
  Stream poses(SampleKind::kPose);
  poses.spool = make_spool(folder, "poses");
  const std::size_t count = 400;
  for (std::size_t i = 0; i < count; ++i) poses.push(sample_of(SampleKind::kPose, static_cast<int>(i)));
  poses.seal();
  const std::string path = poses.spool->path();
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_EQ(bytes.size() % count, 0u);
  const std::size_t record = bytes.size() / count;
  ASSERT_EQ(read_error(poses), "");
  auto rewrite = [&](const std::string& b) { std::ofstream(path, std::ios::binary | std::ios::trunc) << b; };
  const std::string in_file = "spool file '" + path + "': ";
  // Sample k's record straddles the reader's 64 KiB buffer: cut at its start, inside its length, inside its fields.
  const std::size_t k = kReaderBuffer / record;
  ASSERT_GT((k + 1) * record, kReaderBuffer);
  rewrite(bytes.substr(0, k * record));
  EXPECT_EQ(read_error(poses), in_file + "ends before sample " + std::to_string(k));
  rewrite(bytes.substr(0, k * record + 2));
  EXPECT_EQ(read_error(poses), in_file + "ends before sample " + std::to_string(k));
  rewrite(bytes.substr(0, k * record + 4 + 100));
  EXPECT_EQ(read_error(poses), in_file + "ends inside sample " + std::to_string(k));
  rewrite(bytes.substr(0, 3 * record + 4));  // a length and no fields, within the first read
  EXPECT_EQ(read_error(poses), in_file + "ends inside sample 3");
  // A length beyond the file's end (not allocated: the file is looked at first) and one shorter than a pose's fields.
  std::string corrupt = bytes;
  const std::uint32_t huge = 0xfffffff0u, short_length = 100;
  std::memcpy(&corrupt[5 * record], &huge, sizeof huge);
  rewrite(corrupt);
  EXPECT_EQ(read_error(poses), in_file + "ends inside sample 5");
  {
    // The same in a child whose address space may grow by 256 MiB only: a 4 GiB buffer would be std::bad_alloc.
    const pid_t child = ::fork();
    if (child == 0) {
      long pages = 0;
      std::ifstream("/proc/self/statm") >> pages;
      const rlim_t room = static_cast<rlim_t>(pages) * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE)) + (rlim_t{256} << 20);
      const rlimit limit{room, room};
      if (::setrlimit(RLIMIT_AS, &limit) != 0) std::_Exit(3);
      try {
        std::_Exit(read_error(poses) == in_file + "ends inside sample 5" ? 0 : 1);
      } catch (const std::bad_alloc&) {
        std::_Exit(2);
      }
    }
    ASSERT_GT(child, 0);
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  }
  corrupt = bytes;
  std::memcpy(&corrupt[5 * record], &short_length, sizeof short_length);
  rewrite(corrupt);
  EXPECT_EQ(read_error(poses), in_file + "a record ends early (the file was changed while read?)");
  // No file, and one that cannot be read (a folder in its place: open(2) succeeds, read(2) fails).
  fs::remove(path);
  EXPECT_EQ(read_error(poses), "cannot read the spool file '" + path + "'");
  fs::create_directory(path);
  EXPECT_EQ(read_error(poses), "cannot read the spool file '" + path + "': " + std::strerror(EISDIR));
  fs::remove(path);
}

TEST(BoundedStreams, ImuStepsGivesTheMedianAndTheGapsOfTwoPasses) {
  // 10 ms steps with four gaps: 80 ms before sample 20, 35 ms before 50, 80 ms before 70, 200 ms before 90. The
  // first gap above 3 x 10 ms is the 80 ms one before sample 20, not the shortest (35 ms, the first in step order).
  std::vector<ImuSample> samples;
  Timestamp t = 5'000'000;
  for (int i = 0; i < 120; ++i) {
    const Timestamp step = i == 20 ? 80'000'000 : i == 50 ? 35'000'000 : i == 70 ? 80'000'000 : i == 90 ? 200'000'000 : 10'000'000;
    if (i > 0) t += step;
    samples.push_back(ImuSample{t, Vec3::Constant(i), Vec3::Constant(-i)});
  }
  const auto folder = std::make_shared<const SpoolFolder>();
  Stream held(SampleKind::kImu), spooled(SampleKind::kImu);
  spooled.spool = make_spool(folder, "imu");
  for (const ImuSample& s : samples) {
    held.push(Sample(s));
    spooled.push(Sample(s));
  }
  spooled.seal();
  // Two passes, independently: the median by nth_element, then every step above the limit in order.
  std::vector<Timestamp> steps;
  for (std::size_t i = 1; i < samples.size(); ++i) steps.push_back(samples[i].t - samples[i - 1].t);
  std::vector<Timestamp> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const Timestamp median = sorted[sorted.size() / 2];
  ASSERT_EQ(median, 10'000'000);
  EXPECT_EQ(median_step(samples), median);
  EXPECT_EQ(median_step(spooled), median);
  for (double factor : {1.5, 3.0, 5.0, 10.0, 30.0}) {
    std::size_t gaps = 0, first = 0;
    Timestamp first_step = 0, first_time = 0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      if (static_cast<double>(steps[i]) > factor * static_cast<double>(median) && gaps++ == 0) {
        first = i + 1;
        first_step = steps[i];
        first_time = samples[i + 1].t;
      }
    }
    for (const Stream* s : {&held, &spooled}) {
      const ImuSteps got = imu_steps(*s, factor);
      EXPECT_EQ(got.median, median) << factor;
      EXPECT_EQ(got.gaps, gaps) << factor;
      if (gaps == 0) continue;
      EXPECT_EQ(got.first_gap, first) << factor;
      EXPECT_EQ(got.first_gap_step, first_step) << factor;
      EXPECT_EQ(got.first_gap_time, first_time) << factor;
    }
  }
  EXPECT_EQ(imu_steps(held, 3.0).gaps, 4u);  // the cases above cover 4, 3 and 1 gaps and none
  EXPECT_EQ(imu_steps(held, 5.0).gaps, 3u);
  EXPECT_EQ(imu_steps(held, 10.0).gaps, 1u);
  EXPECT_EQ(imu_steps(held, 30.0).gaps, 0u);
}

TEST(BoundedStreams, PoseInterpolatorEqualsTheBinarySearch) {
  Stream poses(SampleKind::kPose);
  const Timestamp times[] = {100, 130, 131, 200, 260, 400, 401, 402, 700};
  int k = 0;
  for (Timestamp t : times) {
    Sample s = sample_of(SampleKind::kPose, k++);
    std::get<PoseSample>(s).t = t;
    poses.push(std::move(s));
  }
  // Every sample time, times between, the ends, outside, and a time going back (the reader starts over).
  const Timestamp asked[] = {99, 100, 101, 129, 130, 131, 150, 200, 259, 300, 401, 550, 699, 700, 701, 120, 135, 700};
  PoseInterpolator at(poses);
  for (Timestamp t : asked) {
    PoseSample want, got;
    const bool inside = interpolate_pose(poses.poses(), t, want);
    ASSERT_EQ(at.at(t, got), inside) << t;
    if (inside) {
      EXPECT_TRUE(same(got, want)) << "t = " << t;
    }
  }
}

/// A fresh folder under the system's temporary folder, made $TMPDIR for the scope; then TMPDIR is as it was and the
/// folder is removed (also when an assertion returns early).
class ScopedTmpdir {
 public:
  explicit ScopedTmpdir(const std::string& pattern)
      : path_(fs::temp_directory_path() / fs::unique_path(pattern)) {
    fs::create_directories(path_);
    const char* before = std::getenv("TMPDIR");
    had_ = before != nullptr;
    if (had_) saved_ = before;
    ::setenv("TMPDIR", path_.string().c_str(), 1);
  }
  ~ScopedTmpdir() {
    if (had_) ::setenv("TMPDIR", saved_.c_str(), 1);
    else ::unsetenv("TMPDIR");
    boost::system::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScopedTmpdir(const ScopedTmpdir&) = delete;
  ScopedTmpdir& operator=(const ScopedTmpdir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  bool had_ = false;
  std::string saved_;
};

/// The number of spool folders under `dir`.
std::size_t spool_folders(const fs::path& dir) {
  std::size_t n = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it)
    if (it->path().filename().string().rfind("slvnav-spool-", 0) == 0) ++n;
  return n;
}

TEST(BoundedStreams, ASpooledScenarioHasTheHeldOnesSamplesAndLeavesNoFolder) {
  PluginRegistry r = testing::test_registry();
  Diagnostics d;
  const std::string file = testing::data_file("valid/basic.yaml");  // truth, IMU, fixes; four methods
  const RunPlan plan = build_plan_from_tree(load_config_file(file, d), file, r);
  const ScopedTmpdir scoped("slvnav-bounded-%%%%-%%%%");
  const fs::path& tmp = scoped.path();
  {
    const ScenarioData held = run_scenario(plan, r);
    const ScenarioData spooled = run_scenario(plan, r, true);
    EXPECT_EQ(spool_folders(tmp), 1u);
    for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
      const Stream& a = held.outputs[i][0];
      const Stream& b = spooled.outputs[i][0];
      ASSERT_TRUE(b.spool != nullptr || b.size() == 0) << plan.nodes[i].name;
      EXPECT_EQ(a.recorded(), b.recorded()) << plan.nodes[i].name;
      if (b.size() == 0) continue;  // released: nothing reads it after the scenario
      ASSERT_EQ(a.size(), b.size()) << plan.nodes[i].name;
      std::size_t n = 0;
      for (StreamReader x(a), y(b); !x.done(); x.next(), y.next(), ++n)
        ASSERT_TRUE(same(x.sample(), y.sample())) << plan.nodes[i].name << " sample " << n;
    }
    // The methods' numbers do not depend on where the streams were.
    const ComparisonResult keep = run_comparison(plan, r, {}, 1);
    const ComparisonResult drop = run_comparison(plan, r, {}, 2, {}, RowOutput{RowPolicy::kDrop, {}});
    for (std::size_t m = 0; m < keep.evaluations.size(); ++m)
      for (int c = 0; c < kNumErrorChannels; ++c)
        EXPECT_TRUE(same_bits(keep.evaluations[m].stats[static_cast<std::size_t>(c)].rmse,
                              drop.evaluations[m].stats[static_cast<std::size_t>(c)].rmse));
  }
  EXPECT_EQ(spool_folders(tmp), 0u);  // removed with the last ScenarioData
}

TEST(BoundedStreams, AKilledRunsSpoolFolderIsRemovedByTheNextRun) {
  const ScopedTmpdir scoped("slvnav-stale-%%%%-%%%%");
  const fs::path& tmp = scoped.path();
  const pid_t child = ::fork();  // a process that has ended: its pid names no process
  if (child == 0) std::_Exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const fs::path dead = tmp / ("slvnav-spool-" + std::to_string(child) + "-dead-0000-0000");
  const fs::path alive = tmp / ("slvnav-spool-" + std::to_string(::getppid()) + "-live-0000-0000");
  const fs::path other = tmp / "slvnav-spool-notapid";
  for (const fs::path& p : {dead, alive, other}) {
    fs::create_directories(p);
    std::ofstream((p / "0_0").string()) << "spooled samples";
  }
  {
    const SpoolFolder folder;
    EXPECT_EQ(folder.path().rfind((tmp / ("slvnav-spool-" + std::to_string(::getpid()) + "-")).string(), 0), 0u)
        << folder.path();
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_TRUE(fs::exists(alive));  // its process runs: its run is not finished
    EXPECT_TRUE(fs::exists(other));  // not a spool folder's name
  }
}

TEST(BoundedPairs, PairFileGivesPairVectorsMetricsBitForBit) {
  // A wandering trajectory of 2000 pairs (six of PairFile's blocks), the estimate drifting and rotating off it;
  // in the file from the first pair (a limit of 0), moved there at the 701st, and held (the default limit).
  for (const std::size_t limit : {std::size_t{0}, std::size_t{700}, PairFile::kHeldLimit}) {
  SCOPED_TRACE("held limit " + std::to_string(limit));
  std::vector<PosePair> pairs;
  PairFile spilled(limit);
  for (int k = 0; k < 2000; ++k) {
    const double s = 0.01 * k;
    PosePair p;
    p.t = 100'000'000LL * k;
    p.p_ref = Vec3(10 * std::sin(s), 7 * std::cos(0.7 * s), 0.3 * s);
    p.C_ref = so3_exp(Vec3(0.1 * std::sin(s), 0.05, s));
    p.p_est = 1.01 * p.p_ref + Vec3(0.02 * s, -0.01 * s, 0.001 * s * s);
    p.C_est = so3_exp(Vec3(0.001 * s, -0.002, 0.0005 * s)) * p.C_ref;
    pairs.push_back(p);
    spilled.push_back(p);
  }
  ASSERT_EQ(spilled.size(), pairs.size());
  EXPECT_EQ(spilled.spilled(), limit < pairs.size());
  EXPECT_EQ(spilled.held() != nullptr, limit >= pairs.size());
  for (std::size_t k : {std::size_t{0}, std::size_t{327}, std::size_t{1999}, std::size_t{5}})
    EXPECT_TRUE(same_matrix(spilled.at(k).C_est, pairs[k].C_est) && spilled.at(k).t == pairs[k].t) << k;
  TrajectoryMetricsOptions options;
  options.alignments = {Alignment::kSim3, Alignment::kSe3, Alignment::kPosYaw, Alignment::kFirstPose};
  const TrajectoryMetrics a = trajectory_metrics(pairs, options);
  const TrajectoryMetrics b = trajectory_metrics(spilled, options);
  ASSERT_EQ(a.ate.size(), b.ate.size());
  for (std::size_t i = 0; i < a.ate.size(); ++i) {
    EXPECT_TRUE(a.ate[i].refused.empty()) << a.ate[i].refused;
    EXPECT_TRUE(same_bits(a.ate[i].translation_m.rmse, b.ate[i].translation_m.rmse));
    EXPECT_TRUE(same_bits(a.ate[i].translation_m.median, b.ate[i].translation_m.median));
    EXPECT_TRUE(same_bits(a.ate[i].rotation_deg.max, b.ate[i].rotation_deg.max));
    EXPECT_TRUE(same_bits(a.ate[i].transform.scale, b.ate[i].transform.scale));
  }
  ASSERT_TRUE(a.rpe.refused.empty()) << a.rpe.refused;
  ASSERT_EQ(a.rpe.lengths.size(), b.rpe.lengths.size());
  EXPECT_TRUE(same_bits(a.rpe.path_length_m, b.rpe.path_length_m));
  for (std::size_t i = 0; i < a.rpe.lengths.size(); ++i) {
    EXPECT_GT(a.rpe.lengths[i].translation_m.count, 0u);
    EXPECT_EQ(a.rpe.lengths[i].translation_m.count, b.rpe.lengths[i].translation_m.count);
    EXPECT_TRUE(same_bits(a.rpe.lengths[i].translation_m.mean, b.rpe.lengths[i].translation_m.mean));
    EXPECT_TRUE(same_bits(a.rpe.lengths[i].rotation_deg.median, b.rpe.lengths[i].rotation_deg.median));
  }
}
}

TEST(BoundedPairs, APairFileMakesItsFileOnlyWhenThePairsOutgrowTheLimit) {
  const ScopedTmpdir scoped("slvnav-pairs-%%%%-%%%%");
  const fs::path& tmp = scoped.path();
  {
    PairFile pairs(10);
    PosePair p;
    for (int k = 0; k < 10; ++k) {
      p.t = k;
      pairs.push_back(p);
    }
    EXPECT_FALSE(pairs.spilled());
    EXPECT_EQ(spool_folders(tmp), 0u);  // no file while held
    p.t = 10;
    pairs.push_back(p);
    EXPECT_TRUE(pairs.spilled());
    EXPECT_EQ(pairs.held(), nullptr);
    EXPECT_EQ(spool_folders(tmp), 1u);  // "slvnav-spool-<pid>-pairs-....bin"
    for (std::size_t k = 0; k <= 10; ++k) EXPECT_EQ(pairs.at(k).t, static_cast<Timestamp>(k));
  }
  EXPECT_EQ(spool_folders(tmp), 0u);  // removed with the PairFile
}

TEST(BoundedPairs, SpilledErrorValuesGiveTheVectorsStatisticsBitForBit) {
  // Odd and even counts, with repeated values and exact zeros (the selection must land on ties as nth_element does),
  // held in blocks of 7 so that most values are spilled.
  for (std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{8}, std::size_t{1001},
                        std::size_t{1000}}) {
    std::vector<double> values;
    ValueList list(7);
    for (std::size_t i = 0; i < n; ++i) {
      const double v = i % 5 == 0 ? 0.0 : i % 3 == 0 ? 0.125 : std::fabs(std::sin(0.37 * static_cast<double>(i))) * 3.0;
      values.push_back(v);
      list.push_back(v);
    }
    EXPECT_EQ(list.spilled(), n >= 7);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k : {std::size_t{0}, n / 2, n - 1})
      if (list.spilled()) {
        EXPECT_TRUE(same_bits(list.select(k), sorted[k])) << n << " " << k;
      }
    const ErrorStats a = error_stats(values), b = error_stats(list);
    EXPECT_EQ(a.count, b.count);
    EXPECT_TRUE(same_bits(a.mean, b.mean) && same_bits(a.rmse, b.rmse) && same_bits(a.max, b.max)) << n;
    EXPECT_TRUE(same_bits(a.median, b.median)) << n << ": " << a.median << " against " << b.median;
  }
}

/// Peak resident memory (KiB) of `slvnav compare` on the ten-hour flight cropped to `seconds`, in a child process.
long peak_rss_kib(int seconds, const fs::path& dir) {
  const fs::path config = dir / ("flight_" + std::to_string(seconds) + ".yaml");
  std::ofstream(config.string()) << "include: " << SLVNAV_SOURCE_DIR << "/config/paper/long_flight.yaml\n"
                                 << "duration_s: " << seconds << "\n";
  const std::string out = (dir / ("out_" + std::to_string(seconds))).string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    ::execl(SLVNAV_EXE, SLVNAV_EXE, "compare", config.c_str(), "--quiet", "--no-supervisor", "--out", out.c_str(),
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int status = 0;
  struct rusage usage {};
  if (pid < 0 || ::wait4(pid, &status, 0, &usage) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return -1;
  return usage.ru_maxrss;  // KiB on Linux
}

// AddressSanitizer keeps freed blocks in its quarantine (256 MiB by default) and adds its shadow memory, so a
// sanitized slvnav's peak RSS grows with the bytes it allocates and frees, not with what it holds: the figure this
// test judges exists only in an unsanitized build (the Release suite of .ci/run).
#if defined(__SANITIZE_ADDRESS__)
#define SLVNAV_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLVNAV_TEST_ASAN 1
#endif
#endif

TEST(BoundedMemory, PeakMemoryDoesNotGrowWithTheFlight) {
#ifdef SLVNAV_TEST_ASAN
  GTEST_SKIP() << "peak RSS under AddressSanitizer measures its quarantine, not the engine";
#endif
  // Before the spool, memory grew by 24-29 KiB per flight second (README "Memory and time over flight length"):
  // 13-15 MiB from 60 to 600 s, measured 10 MiB for this pair (24.0 -> 34.0 MiB). A bounded engine grows by
  // allocator noise only; 2 MiB over 540 s is 3.8 KiB a flight second, a sixth of the streams' growth.
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-rss-%%%%-%%%%");
  fs::create_directories(dir);
  const long short_flight = peak_rss_kib(60, dir);
  const long long_flight = peak_rss_kib(600, dir);
  fs::remove_all(dir);
  ASSERT_GT(short_flight, 0);
  ASSERT_GT(long_flight, 0);
  std::printf("peak RSS: 60 s flight %ld KiB, 600 s flight %ld KiB\n", short_flight, long_flight);
  EXPECT_LT(long_flight - short_flight, 2 * 1024) << "60 s: " << short_flight << " KiB, 600 s: " << long_flight;
}

}  // namespace
}  // namespace slvnav::engine
