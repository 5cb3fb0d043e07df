// The scenario's streams: held in vectors or spooled to a file (runner.hpp Stream), read back in order
// (StreamReader), and a pose stream interpolated as it is read (PoseInterpolator).
//
// A spool file is a sequence of records, each a 4-byte length and the sample's fields in their in-memory binary
// form (doubles and integers as they are, so a sample read back is bit for bit the one pushed). It is written through
// a StreamedFile (a 64 KiB buffer) while its producer runs, flushed by Stream::seal(), and read by one StreamReader
// per consumer, each with its own 64 KiB buffer filled by read(2) and its records decoded in place (stdio's fread,
// two calls a record, cost twice the decoding). The folder ("slvnav-spool-<pid>-...") lives under the system's
// temporary folder and is removed with the last ScenarioData that refers to it; one a killed process left behind is
// removed by the next run that makes a spool folder there.
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include "stream_spool.hpp"

#include <boost/filesystem.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <stdexcept>

namespace slvnav::engine {

namespace fs = boost::filesystem;

// ---- the folder and the files ----

namespace {

constexpr const char* kSpoolPrefix = "slvnav-spool-";

/// Removes the spool folders under `base` whose process has ended ("slvnav-spool-<pid>-..."): what a process killed
/// mid-run (the supervisor's time limit, a signal) left behind, which may be gigabytes of images.
void remove_stale_folders(const fs::path& base) {
  boost::system::error_code ec;
  for (fs::directory_iterator it(base, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(kSpoolPrefix, 0) != 0) continue;
    const std::string rest = name.substr(std::strlen(kSpoolPrefix));
    char* after = nullptr;
    const long pid = std::strtol(rest.c_str(), &after, 10);
    if (pid <= 0 || after == nullptr || *after != '-') continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    boost::system::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

}  // namespace

SpoolFolder::SpoolFolder() {
  const fs::path base = fs::temp_directory_path();
  remove_stale_folders(base);
  boost::system::error_code ec;
  const std::string prefix = kSpoolPrefix + std::to_string(::getpid()) + "-";
  for (int attempt = 0; attempt < 16; ++attempt) {
    const fs::path p = base / fs::unique_path(prefix + "%%%%-%%%%-%%%%");
    if (fs::create_directory(p, ec) && !ec) {
      path_ = p.string();
      return;
    }
  }
  throw RuntimeError("cannot create a spool folder for the scenario's streams in '" + base.string() +
                     "' (" + ec.message() + "); set TMPDIR to a writable folder");
}

SpoolFolder::~SpoolFolder() {
  boost::system::error_code ec;
  fs::remove_all(path_, ec);  // best effort: a destructor cannot report
}

Spool::Spool(std::shared_ptr<const SpoolFolder> folder, const std::string& name)
    : folder_(std::move(folder)), path_((fs::path(folder_->path()) / name).string()), out_(path_) {}

Spool::~Spool() {
  boost::system::error_code ec;
  fs::remove(path_, ec);
}

void Spool::seal() {
  if (!sealed_) out_.close();
  sealed_ = true;
}

std::shared_ptr<Spool> make_spool(const std::shared_ptr<const SpoolFolder>& folder, const std::string& name) {
  return std::make_shared<Spool>(folder, name);
}

// ---- the records ----

namespace {

struct Writer {
  std::string& out;
  template <typename T>
  void raw(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <typename Derived>
  void matrix(const Eigen::MatrixBase<Derived>& m) {
    out.append(reinterpret_cast<const char*>(m.derived().data()), sizeof(double) * static_cast<std::size_t>(m.size()));
  }
};

struct Reader {
  const char* p;
  const char* end;
  const std::string& path;
  // Inline, so that each field's copy has its size at compile time (a few moves, not a memcpy call).
  void take(void* dst, std::size_t n) {
    if (static_cast<std::size_t>(end - p) < n) ends_early(path);
    std::memcpy(dst, p, n);
    p += n;
  }
  [[noreturn]] static void ends_early(const std::string& path) {
    throw RuntimeError("spool file '" + path + "': a record ends early (the file was changed while read?)");
  }
  template <typename T>
  void raw(T& v) {
    take(&v, sizeof v);
  }
  template <typename Derived>
  void matrix(Eigen::MatrixBase<Derived>& m) {
    take(m.derived().data(), sizeof(double) * static_cast<std::size_t>(m.size()));
  }
};

// One function per alternative serves both directions (IO = Writer or Reader; S = const T or T), so that no field
// can be written and not read back.
template <typename IO, typename S>
void fields_imu(IO& io, S& v) {
  io.raw(v.t);
  io.matrix(v.gyro);
  io.matrix(v.accel);
}
template <typename IO, typename S>
void fields_pose(IO& io, S& v) {
  io.raw(v.t);
  io.matrix(v.C_bw);
  io.matrix(v.p_w);
  io.matrix(v.v_w);
  io.matrix(v.omega_b);
  io.matrix(v.f_b);
  io.matrix(v.bias_gyro);
  io.matrix(v.bias_accel);
  io.raw(v.flags);
}
template <typename IO, typename S>
void fields_cross(IO& io, S& v) {
  io.raw(v.t);
  io.matrix(v.p0_px);
  io.matrix(v.p1_px);
  io.matrix(v.p2_px);
  io.matrix(v.origin_px);
  io.raw(v.track);
}
template <typename IO, typename S>
void fields_slv(IO& io, S& v) {
  io.raw(v.t);
  io.raw(v.track);
  io.matrix(v.R_oc);
  io.matrix(v.T_oc);
  io.raw(v.height);
  io.raw(v.has_relative);
  io.raw(v.t_prev);
  io.matrix(v.R_rel_b);
  io.matrix(v.d_b);
  io.raw(v.height_prev);
  io.raw(v.has_observation);
  fields_cross(io, v.observation);
}
template <typename IO, typename S>
void fields_truth(IO& io, S& v) {
  io.raw(v.t);
  io.raw(v.segment.family);
  io.raw(v.segment.line);
  io.raw(v.segment.node);
  io.raw(v.x_sign);
  io.matrix(v.node_w);
  io.raw(v.direction);
  io.raw(v.track);
}

// The alternatives with a size of their own: the size first, then the contents.
void write_sized(Writer& w, const VectorMeasurement& v) {
  w.raw(v.t);
  w.raw(static_cast<std::int32_t>(v.z.size()));
  w.raw(static_cast<std::int32_t>(v.R.rows()));
  w.raw(static_cast<std::int32_t>(v.R.cols()));
  w.matrix(v.z);
  w.matrix(v.R);
}
void read_sized(Reader& r, VectorMeasurement& v) {
  std::int32_t n = 0, rows = 0, cols = 0;
  r.raw(v.t);
  r.raw(n);
  r.raw(rows);
  r.raw(cols);
  if (n < 0 || n > VectorMeasurement::kMaxDim || rows < 0 || rows > VectorMeasurement::kMaxDim || cols < 0 ||
      cols > VectorMeasurement::kMaxDim)
    throw RuntimeError("spool file '" + r.path + "': a vector measurement of impossible size");
  v.z.resize(n);
  v.R.resize(rows, cols);
  r.matrix(v.z);
  r.matrix(v.R);
}
void write_sized(Writer& w, const GrayImage& v) {
  w.raw(v.t);
  w.raw(v.width);
  w.raw(v.height);
  w.raw(v.stride);
  w.raw(static_cast<std::uint64_t>(v.pixels.size()));
  w.out.append(reinterpret_cast<const char*>(v.pixels.data()), v.pixels.size());
}
void read_sized(Reader& r, GrayImage& v) {
  std::uint64_t n = 0;
  r.raw(v.t);
  r.raw(v.width);
  r.raw(v.height);
  r.raw(v.stride);
  r.raw(n);
  if (n > static_cast<std::uint64_t>(r.end - r.p))
    throw RuntimeError("spool file '" + r.path + "': an image larger than its record");
  v.pixels.resize(static_cast<std::size_t>(n));
  r.take(v.pixels.data(), v.pixels.size());
}
void write_sized(Writer& w, const FloorFeatures& v) {
  w.raw(v.t);
  w.raw(v.has_centre);
  w.matrix(v.centre_px);
  w.raw(static_cast<std::uint64_t>(v.nodes_px.size()));
  for (const Vec2& n : v.nodes_px) w.matrix(n);
  w.raw(static_cast<std::uint64_t>(v.crossings.size()));
  for (const FloorFeatures::Crossing& c : v.crossings) {
    w.matrix(c.px);
    w.raw(c.laser);
  }
}
void read_sized(Reader& r, FloorFeatures& v) {
  std::uint64_t n = 0;
  r.raw(v.t);
  r.raw(v.has_centre);
  r.matrix(v.centre_px);
  r.raw(n);
  if (n > static_cast<std::uint64_t>(r.end - r.p) / sizeof(Vec2))
    throw RuntimeError("spool file '" + r.path + "': more nodes than the record holds");
  v.nodes_px.resize(static_cast<std::size_t>(n));
  for (Vec2& x : v.nodes_px) r.matrix(x);
  r.raw(n);
  if (n > static_cast<std::uint64_t>(r.end - r.p) / sizeof(Vec2))
    throw RuntimeError("spool file '" + r.path + "': more crossings than the record holds");
  v.crossings.resize(static_cast<std::size_t>(n));
  for (FloorFeatures::Crossing& c : v.crossings) {
    r.matrix(c.px);
    r.raw(c.laser);
  }
}

struct Encode {
  Writer& w;
  void operator()(const ImuSample& v) const { fields_imu(w, v); }
  void operator()(const PoseSample& v) const { fields_pose(w, v); }
  void operator()(const CrossLightObservation& v) const { fields_cross(w, v); }
  void operator()(const SlvMeasurement& v) const { fields_slv(w, v); }
  void operator()(const FeatureTruth& v) const { fields_truth(w, v); }
  void operator()(const VectorMeasurement& v) const { write_sized(w, v); }
  void operator()(const GrayImage& v) const { write_sized(w, v); }
  void operator()(const FloorFeatures& v) const { write_sized(w, v); }
};

struct Decode {
  Reader& r;
  void operator()(ImuSample& v) const { fields_imu(r, v); }
  void operator()(PoseSample& v) const { fields_pose(r, v); }
  void operator()(CrossLightObservation& v) const { fields_cross(r, v); }
  void operator()(SlvMeasurement& v) const { fields_slv(r, v); }
  void operator()(FeatureTruth& v) const { fields_truth(r, v); }
  void operator()(VectorMeasurement& v) const { read_sized(r, v); }
  void operator()(GrayImage& v) const { read_sized(r, v); }
  void operator()(FloorFeatures& v) const { read_sized(r, v); }
};

/// The Sample holding a default alternative `k`.
template <std::size_t... I>
Sample sample_of_kind(std::size_t k, std::index_sequence<I...>) {
  Sample s;
  ((k == I ? static_cast<void>(s.emplace<I>()) : static_cast<void>(0)), ...);
  return s;
}

template <std::size_t... I>
SampleVectors vectors_of_kind(std::size_t k, std::index_sequence<I...>) {
  SampleVectors v;
  ((k == I ? static_cast<void>(v.emplace<I>()) : static_cast<void>(0)), ...);
  return v;
}

constexpr std::size_t kReadBuffer = std::size_t{1} << 16;

}  // namespace

void Spool::append(const Sample& s) {
  record_.assign(sizeof(std::uint32_t), '\0');
  Writer w{record_};
  std::visit(Encode{w}, s);
  const std::uint32_t n = static_cast<std::uint32_t>(record_.size() - sizeof(std::uint32_t));
  std::memcpy(record_.data(), &n, sizeof n);
  out_.write(record_);
}

// ---- Stream ----

Stream::Stream(SampleKind k)
    : kind(k),
      samples(vectors_of_kind(static_cast<std::size_t>(k), std::make_index_sequence<std::variant_size_v<Sample>>())) {}

void Stream::check_held() const {
  if (spool)
    throw std::logic_error("a spooled stream (run_scenario with bounded) is read with StreamReader, not as a vector");
}

Timestamp Stream::time(std::size_t i) const {
  check_held();
  return std::visit([i](const auto& v) { return v[i].t; }, samples);
}

Sample Stream::sample(std::size_t i) const {
  check_held();
  return std::visit([i](const auto& v) { return Sample(v[i]); }, samples);
}

void Stream::push(Sample&& s) {
  const Timestamp t = time_of(s);
  if (count_ == 0) first_t_ = t;
  last_t_ = t;
  ++count_;
  if (spool) {
    spool->append(s);
    return;
  }
  std::visit([&s](auto& v) { v.push_back(std::get<typename std::decay_t<decltype(v)>::value_type>(std::move(s))); },
             samples);
}

void Stream::crop_after(Timestamp t_max) {
  if (count_ == 0 || last_t_ <= t_max) return;
  if (spool) {
    // The samples are in time order: the first count_ ones up to t_max are kept (the file is left as it is, the
    // readers stop at count_).
    seal();
    StreamReader r(*this);
    std::size_t kept = 0;
    Timestamp last = first_t_;
    for (; !r.done() && r.time() <= t_max; r.next()) {
      ++kept;
      last = r.time();
    }
    count_ = kept;
    last_t_ = last;
    return;
  }
  std::visit([t_max](auto& v) {
    v.erase(std::find_if(v.begin(), v.end(), [t_max](const auto& x) { return x.t > t_max; }), v.end());
  }, samples);
  count_ = std::visit([](const auto& v) { return v.size(); }, samples);
  if (count_ > 0) last_t_ = std::visit([](const auto& v) { return v.back().t; }, samples);
}

void Stream::seal() {
  if (spool) spool->seal();
}

void Stream::release() {
  released += size();
  count_ = 0;
  spool.reset();  // removes the file
  // An empty vector assigned, which frees the memory (clear() or `= {}` would keep the capacity).
  std::visit([](auto& v) { v = std::decay_t<decltype(v)>(); }, samples);
}

// ---- StreamReader ----

StreamReader::StreamReader(const Stream& stream) : stream_(stream) {
  if (stream_.spool) {
    fd_ = ::open(stream_.spool->path().c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw RuntimeError("cannot read the spool file '" + stream_.spool->path() + "'");
    // new char[], not a vector: its 64 KiB are not zeroed (a reader is made per stream and method).
    buffer_.reset(new char[kReadBuffer]);
    capacity_ = kReadBuffer;
  }
  current_ = sample_of_kind(static_cast<std::size_t>(stream_.kind), std::make_index_sequence<std::variant_size_v<Sample>>());
  load();
}

StreamReader::~StreamReader() {
  if (fd_ >= 0) ::close(fd_);
}

void StreamReader::next() {
  ++index_;
  load();
}

void StreamReader::rewind() {
  index_ = 0;
  if (fd_ >= 0) {
    if (::lseek(fd_, 0, SEEK_SET) != 0)
      throw RuntimeError("cannot read the spool file '" + stream_.spool->path() + "' again: " + std::strerror(errno));
    begin_ = end_ = 0;
    read_end_ = 0;
  }
  load();
}

// At least `want` unread bytes in the buffer, false when the file ends first. Inline: nearly every record is there.
inline bool StreamReader::fill(std::size_t want) { return end_ - begin_ >= want || refill(want); }

bool StreamReader::refill(std::size_t want) {
  const std::string& path = stream_.spool->path();
  // The unread bytes (part of a record that straddles the buffer's end) move to the front; the rest is read after.
  const std::size_t have = end_ - begin_;
  std::memmove(buffer_.get(), buffer_.get() + begin_, have);
  begin_ = 0;
  end_ = have;
  if (want > capacity_) {
    // A record larger than the buffer (an image): the buffer grows to it, after a look at the file's size, so that
    // a corrupt length cannot allocate more than the file holds.
    struct stat st {};
    if (::fstat(fd_, &st) != 0)
      throw RuntimeError("cannot read the spool file '" + path + "': " + std::strerror(errno));
    const std::uint64_t size = static_cast<std::uint64_t>(std::max<off_t>(st.st_size, 0));
    if (read_end_ + (want - have) > size) return false;
    std::unique_ptr<char[]> larger(new char[want]);
    std::memcpy(larger.get(), buffer_.get(), have);
    buffer_ = std::move(larger);
    capacity_ = want;
  }
  while (end_ < want) {
    const ssize_t got = ::read(fd_, buffer_.get() + end_, capacity_ - end_);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError("cannot read the spool file '" + path + "': " + std::strerror(errno));
    }
    if (got == 0) return false;
    end_ += static_cast<std::size_t>(got);
    read_end_ += static_cast<std::uint64_t>(got);
  }
  return true;
}

void StreamReader::load() {
  if (done()) return;
  if (fd_ < 0) {
    std::visit([&](const auto& v) { current_ = v[index_]; }, stream_.samples);
    return;
  }
  const std::string& path = stream_.spool->path();
  std::uint32_t n = 0;
  if (!fill(sizeof n)) throw RuntimeError("spool file '" + path + "': ends before sample " + std::to_string(index_));
  std::memcpy(&n, buffer_.get() + begin_, sizeof n);
  if (!fill(sizeof n + n))
    throw RuntimeError("spool file '" + path + "': ends inside sample " + std::to_string(index_));
  const char* record = buffer_.get() + begin_ + sizeof n;
  begin_ += sizeof n + n;
  Reader r{record, record + n, path};
  std::visit(Decode{r}, current_);
}

// ---- PoseInterpolator ----

PoseInterpolator::PoseInterpolator(const Stream& poses) : stream_(poses), reader_(poses) {}

bool PoseInterpolator::at(Timestamp t, PoseSample& out) {
  if (stream_.empty() || t < stream_.first_time() || t > stream_.last_time()) return false;
  if (have_a_ && t < a_.t) {  // before the window: from the start
    reader_.rewind();
    have_a_ = have_b_ = false;
  }
  if (!have_a_) {
    a_ = reader_.get<PoseSample>();
    have_a_ = true;
    have_b_ = stream_.size() > 1;
    if (have_b_) reader_.next();
  }
  // a_ becomes the last sample at or before t, the reader's current sample the one after it (interpolate_pose's lo
  // and hi). The samples passed are read in place and only a_ is copied, once a sample (a copy is 232 bytes); the
  // reader never passes the last sample, which stays hi, as in the binary search.
  while (have_b_ && reader_.get<PoseSample>().t <= t && reader_.index() + 1 < stream_.size()) {
    a_ = reader_.get<PoseSample>();
    reader_.next();
  }
  if (!have_b_) {  // a single sample
    out = a_;
    return true;
  }
  b_ = reader_.get<PoseSample>();
  out = interpolate_between(a_, b_, t);
  return true;
}

// ---- the median step and the gaps ----

namespace {

/// How often each step between consecutive samples occurs, and where first (the sample that ends it).
struct StepCount {
  std::size_t count = 0, first_index = 0;
  Timestamp first_time = 0;
};

// Not copied: last_ points into its own map.
class StepCounter {
 public:
  StepCounter() = default;
  StepCounter(const StepCounter&) = delete;
  StepCounter& operator=(const StepCounter&) = delete;
  void add(Timestamp step, std::size_t index, Timestamp t) {
    // The last step's entry first: a steady IMU has one step, a jittered one a few, so the map is rarely searched.
    if (last_ == counts_.end() || last_->first != step) {
      last_ = counts_.try_emplace(step).first;
      if (last_->second.count == 0) {
        last_->second.first_index = index;
        last_->second.first_time = t;
      }
    }
    ++last_->second.count;
    ++steps_;
  }
  /// The median of the steps as std::nth_element at steps / 2 of the sorted steps gives it (0 without steps).
  Timestamp median() const {
    std::size_t seen = 0;
    for (const auto& [step, c] : counts_) {
      seen += c.count;
      if (seen > steps_ / 2) return step;
    }
    return 0;
  }
  const std::map<Timestamp, StepCount>& counts() const { return counts_; }

 private:
  std::map<Timestamp, StepCount> counts_;
  std::map<Timestamp, StepCount>::iterator last_ = counts_.end();
  std::size_t steps_ = 0;
};

void count_steps(const Stream& imu, StepCounter& c) {
  if (imu.size() < 2) return;
  StreamReader r(imu);
  Timestamp prev = r.time();
  for (r.next(); !r.done(); r.next()) {
    c.add(r.time() - prev, r.index(), r.time());
    prev = r.time();
  }
}

}  // namespace

Timestamp median_step(const std::vector<ImuSample>& samples) {
  StepCounter c;
  for (std::size_t i = 1; i < samples.size(); ++i) c.add(samples[i].t - samples[i - 1].t, i, samples[i].t);
  return c.median();
}

Timestamp median_step(const Stream& imu) {
  StepCounter c;
  count_steps(imu, c);
  return c.median();
}

ImuSteps imu_steps(const Stream& imu, double gap_factor) {
  StepCounter c;
  count_steps(imu, c);
  ImuSteps out;
  out.median = c.median();
  const double limit = gap_factor * static_cast<double>(out.median);
  // The gaps are the steps above the limit; the first is the earliest of their first occurrences.
  for (const auto& [step, n] : c.counts()) {
    if (!(static_cast<double>(step) > limit)) continue;
    if (out.gaps == 0 || n.first_index < out.first_gap) {
      out.first_gap = n.first_index;
      out.first_gap_step = step;
      out.first_gap_time = n.first_time;
    }
    out.gaps += n.count;
  }
  return out;
}

}  // namespace slvnav::engine
