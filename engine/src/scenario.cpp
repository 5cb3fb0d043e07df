// Runs the scenario graph once and records every output port.
#include "plugin_call.hpp"
#include "stream_spool.hpp"

#include <slvnav/engine/runner.hpp>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <set>
#include <thread>

namespace slvnav::engine {

namespace {

template <typename Derived>
bool finite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

/// Records what a node emits, dropping (and counting) samples that would corrupt a consumer.
class RecordingEmitter final : public Emitter {
 public:
  /// `held` counts the samples of every stream of the run (shared by the nodes' emitters, which may run on several
  /// threads: run_scenario), `max_held` its limit.
  RecordingEmitter(const std::string& node, const PluginType& type, std::vector<Stream>& outputs, Report& report,
                   std::atomic<std::uint64_t>& held, std::uint64_t max_held)
      : node_(node), type_(type), outputs_(outputs), report_(report), last_(outputs.size(), std::numeric_limits<Timestamp>::min()),
        held_(held), max_held_(max_held) {}

  void emit(int port, Sample sample) override {
    if (port < 0 || static_cast<std::size_t>(port) >= outputs_.size())
      throw RuntimeError(node_ + ": emitted on port " + std::to_string(port) + ", but type '" + type_.type_name +
                         "' declares " + std::to_string(outputs_.size()) + " output port(s)");
    Stream& s = outputs_[static_cast<std::size_t>(port)];
    if (kind_of(sample) != s.kind)
      throw RuntimeError(node_ + ": emitted a " + std::string(kind_name(kind_of(sample))) + " sample on port '" +
                         type_.output(static_cast<std::size_t>(port)).name + "', declared " + kind_name(s.kind));
    const Timestamp t = time_of(sample);
    Timestamp& last = last_[static_cast<std::size_t>(port)];
    // Named only when something is said: a string per sample was a fifth of the scenario's cost.
    const auto where = [&] { return node_ + "." + type_.output(static_cast<std::size_t>(port)).name; };
    if (!sample_is_finite(sample)) {
      drop("samples_dropped_nonfinite", where() + ": dropped a sample with a non-finite value at t=" + std::to_string(t) + " ns");
      return;
    }
    if (t <= last) {
      drop(t == last ? "samples_dropped_repeated" : "samples_dropped_out_of_order",
           where() + ": dropped a sample at t=" + std::to_string(t) + " ns, not after the previous one (" +
               std::to_string(last) + " ns)");
      return;
    }
    last = t;
    // One atomic increment a sample, not a lock: the sample that would exceed the limit is refused.
    if (held_.fetch_add(1, std::memory_order_relaxed) >= max_held_) {  // before the memory runs out (a rate of 1e5 Hz, a file of years), not after
      throw RuntimeError(where() + ": the scenario's streams would hold more than " + std::to_string(max_held_) +
                         " samples (at t=" + std::to_string(t) + " ns; about 400 bytes each), the limit "
                         "limits.max_samples: lower the node's rate or the run's duration_s, or raise the limit");
    }
    s.push(std::move(sample));
  }

 private:
  void drop(const char* counter, const std::string& message) {
    EngineReporter(report_).count(counter);
    EngineReporter(report_).warn(message);
  }
  const std::string& node_;
  const PluginType& type_;
  std::vector<Stream>& outputs_;
  Report& report_;
  std::vector<Timestamp> last_;
  std::atomic<std::uint64_t>& held_;
  std::uint64_t max_held_;
};

void crop(std::vector<Stream>& outputs, Timestamp t_max) {
  for (auto& s : outputs) s.crop_after(t_max);
}


/// "'imu.imu' (file V1_01_easy/imu0.csv)": a channel and, for a file reader, its file.
std::string describe_channel(const RunPlan& plan, const ChannelRef& c) {
  std::string text = "'" + plan.channel_name(c) + "'";
  const Params& params = plan.nodes[static_cast<std::size_t>(c.node)].params;
  if (params.has("path")) {
    if (const auto* path = std::get_if<std::string>(&params.values().at("path"))) text += " (file " + *path + ")";
  }
  return text;
}

std::string span_text(const Stream& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.3f, %.3f] s", to_seconds(s.first_time()), to_seconds(s.last_time()));
  return buf;
}

bool same_channel(const ChannelRef& c, std::size_t node, std::size_t port) {
  return c.node == static_cast<int>(node) && c.port == static_cast<int>(port);
}

/// Frees each stream that nothing reads after the scenario once its producer and all its consumers have run
/// (`ran`), see run_scenario().
void release_finished(const RunPlan& plan, const std::vector<bool>& ran, ScenarioData& data) {
  std::vector<ChannelRef> read_later = {plan.reference};
  for (const MethodSpec& m : plan.methods) {
    read_later.push_back(m.imu);
    read_later.push_back(m.pose_channel);
    if (!m.initial.explicit_state) read_later.push_back(m.initial.from);
    for (const AidingSpec& a : m.aiding) read_later.push_back(a.channel);
  }
  for (std::size_t j = 0; j < data.outputs.size(); ++j) {
    if (!ran[j]) continue;
    for (std::size_t p = 0; p < data.outputs[j].size(); ++p) {
      bool done = std::none_of(read_later.begin(), read_later.end(), [&](const ChannelRef& c) { return same_channel(c, j, p); });
      for (std::size_t k = 0; done && k < plan.nodes.size(); ++k)
        for (const ChannelRef& c : plan.nodes[k].inputs)
          if (same_channel(c, j, p) && !ran[k]) done = false;
      if (done) data.outputs[j][p].release();
    }
  }
}

/// Every method's IMU (or scored pose channel) must meet the reference in time, or nothing it estimates can be
/// scored: a reader pointed at another sequence's file, or two clocks, would otherwise give an empty evaluation
/// (an RMSE of nothing). No overlap is refused naming both channels and files; an overlap below 90 % of the
/// method's stream is warned on the reference's node (its estimates outside are counted as unscored).
void check_reference_overlap(const RunPlan& plan, ScenarioData& data) {
  if (!plan.reference.valid()) return;
  const Stream& ref = data.stream(plan.reference);
  std::vector<std::pair<ChannelRef, const char*>> checked;  // each channel once, whatever number of methods use it
  for (const MethodSpec& m : plan.methods) {
    const bool inertial = m.kind == MethodSpec::Kind::kInertial;
    const ChannelRef c = inertial ? m.imu : m.pose_channel;
    if (!c.valid()) continue;
    const bool seen = std::any_of(checked.begin(), checked.end(), [&](const auto& x) {
      return x.first.node == c.node && x.first.port == c.port;
    });
    if (seen) continue;
    checked.emplace_back(c, inertial ? "IMU" : "pose channel");
    const Stream& s = data.stream(c);
    const std::string who = "method '" + m.name + "': its " + (inertial ? "IMU " : "pose channel ") +
                            describe_channel(plan, c);
    const std::string reference = "the reference " + describe_channel(plan, plan.reference);
    if (ref.empty() || s.empty()) {
      throw RuntimeError(who + " and " + reference + ": " + (s.empty() ? "the first" : "the reference") +
                         " has no samples" + (plan.duration_s > 0 ? " (after the duration_s crop)" : ""));
    }
    const Timestamp a0 = s.first_time(), a1 = s.last_time();
    const Timestamp r0 = ref.first_time(), r1 = ref.last_time();
    const Timestamp overlap = std::min(a1, r1) - std::max(a0, r0);
    if (overlap < 0 || (overlap == 0 && a0 != a1)) {
      throw RuntimeError(who + " spans " + span_text(s) + " and " + reference + " spans " + span_text(ref) +
                         " (times on the files' clocks): they do not overlap, so nothing could be scored; do both "
                         "files come from one sequence and one clock? (mocap_csv's time_offset_s shifts a pose "
                         "file's clock)");
    }
    const double share = a1 > a0 ? static_cast<double>(overlap) / static_cast<double>(a1 - a0) : 1.0;
    if (share < 0.9) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * share);
      Report& report = data.reports[static_cast<std::size_t>(plan.reference.node)];
      EngineReporter(report).count("reference_partial_overlap");
      EngineReporter(report).warn(reference + " covers only " + buf + " of " + who + " (" + span_text(ref) +
                                  " against " + span_text(s) + "); estimates outside it are not scored");
    }
  }
}

/// Gaps in each IMU channel a method integrates: a step above plan.imu_gap_factor times the channel's median
/// step. Counted (imu_gaps) and warned on the producing node with the first gap, or, with limits.imu_gaps: refuse,
/// a RuntimeError. A node that judges its own gaps (it declares gap_warn_factor: imu_csv, against the file's rows)
/// is left to it. With split, run_method integrates the gaps in steps (split_imu_gap); the warning says so.
void check_imu_gaps(const RunPlan& plan, ScenarioData& data) {
  using Policy = RunPlan::ImuGapPolicy;
  std::vector<ChannelRef> checked;
  for (const MethodSpec& m : plan.methods) {
    const ChannelRef c = m.imu;
    if (m.kind != MethodSpec::Kind::kInertial || !c.valid()) continue;
    if (std::any_of(checked.begin(), checked.end(), [&](const ChannelRef& x) { return x.node == c.node && x.port == c.port; }))
      continue;
    checked.push_back(c);
    if (plan.nodes[static_cast<std::size_t>(c.node)].params.has("gap_warn_factor")) continue;
    const Stream& imu = data.stream(c);
    if (imu.size() < 3) continue;
    // One pass over the stream (the median and the gaps together): this runs before any method starts.
    const ImuSteps steps = imu_steps(imu, plan.imu_gap_factor);
    const std::size_t gaps = steps.gaps;
    if (gaps == 0) continue;
    char text[256];
    std::snprintf(text, sizeof text,
                  "%zu gap(s) longer than %g times the median step (%.3f ms); the first: %.3f s before sample %zu "
                  "(t = %.3f s into the run)",
                  gaps, plan.imu_gap_factor, static_cast<double>(steps.median) * 1e-6,
                  to_seconds(steps.first_gap_step), steps.first_gap, to_seconds(steps.first_gap_time - data.t0));
    const std::string who = "the IMU " + describe_channel(plan, c) + " of method '" + m.name + "'";
    if (plan.imu_gaps == Policy::kRefuse)
      throw RuntimeError(who + ": " + text + "; refused (limits.imu_gaps: refuse), a propagator would integrate "
                                             "straight across it");
    Report& report = data.reports[static_cast<std::size_t>(c.node)];
    EngineReporter(report).count("imu_gaps", static_cast<std::int64_t>(gaps));
    EngineReporter(report).warn(
        who + ": " + text +
        (plan.imu_gaps == Policy::kSplit
             ? "; split (limits.imu_gaps: split): each gap is integrated in steps of the median step on rates "
               "interpolated across it"
             : "; the propagator integrates straight across a gap (limits.imu_gaps: split integrates it in steps, "
               "refuse fails the run)"));
  }
}

}  // namespace

bool sample_is_finite(const Sample& s) {
  struct Visitor {
    bool operator()(const ImuSample& v) const { return finite(v.gyro) && finite(v.accel); }
    bool operator()(const PoseSample& v) const {
      return finite(v.C_bw) && finite(v.p_w) && finite(v.v_w) && finite(v.omega_b) && finite(v.f_b) &&
             finite(v.bias_gyro) && finite(v.bias_accel);
    }
    bool operator()(const CrossLightObservation& v) const {
      return finite(v.p0_px) && finite(v.p1_px) && finite(v.p2_px) && finite(v.origin_px);
    }
    bool operator()(const SlvMeasurement& v) const {
      return finite(v.R_oc) && finite(v.T_oc) && std::isfinite(v.height) && finite(v.R_rel_b) && finite(v.d_b) &&
             std::isfinite(v.height_prev) && (*this)(v.observation);
    }
    bool operator()(const VectorMeasurement& v) const { return finite(v.z) && finite(v.R); }
    bool operator()(const GrayImage& v) const {
      return v.width >= 0 && v.height >= 0 && v.stride >= v.width &&
             v.pixels.size() >= static_cast<std::size_t>(v.stride) * static_cast<std::size_t>(v.height);
    }
    bool operator()(const FeatureTruth& v) const { return finite(v.node_w) && std::isfinite(v.direction); }
    bool operator()(const FloorFeatures& v) const {
      if (v.has_centre && !finite(v.centre_px)) return false;
      for (const Vec2& n : v.nodes_px)
        if (!finite(n)) return false;
      for (const FloorFeatures::Crossing& c : v.crossings)
        if (!finite(c.px) || (c.laser != 0 && c.laser != 1)) return false;
      return true;
    }
  };
  return std::visit(Visitor{}, s);
}

RunPlan with_seed(const RunPlan& plan, std::uint64_t seed) {
  RunPlan p = plan;
  p.seed = seed;
  for (auto& n : p.nodes) n.seed = derive_seed(seed, n.name);
  return p;
}

ScenarioData run_scenario(const RunPlan& plan, const PluginRegistry& registry, bool bounded, int threads) {
  const bool release_unread = bounded;
  ScenarioData data;
  std::shared_ptr<const SpoolFolder> folder;
  if (bounded) {
    folder = std::make_shared<const SpoolFolder>();
    data.spool_folder = folder;
  }
  const std::size_t n = plan.nodes.size();
  data.outputs.resize(n);
  data.reports.resize(n);
  const bool cropping = plan.duration_s > 0.0;
  const Timestamp t_end = cropping ? from_seconds(plan.duration_s) : std::numeric_limits<Timestamp>::max();

  // Instances live until the scenario is recorded; stop() is called on every started node, also on failure.
  std::vector<std::shared_ptr<MeasurementSource>> sources(n);
  std::vector<char> started(n, 0);  // not vector<bool>: nodes on several threads set their own element
  auto stop_all = [&]() {
    for (std::size_t i = 0; i < n; ++i)
      if (started[i]) {
        try {
          const PluginCallScope scope(plan.nodes[i].type->identity, plan.nodes[i].name, "stop");
          sources[i]->stop();
        } catch (...) {
        }
      }
  };
  std::vector<std::unique_ptr<EngineReporter>> reporters(n);
  std::atomic<std::uint64_t> held{0};  // samples in all streams (crops do not give any back: the limit is on what was emitted)
  try {
    // Generators (nodes without inputs) first: they fix t0, the start of the crop window.
    std::vector<std::size_t> generators, consumers;
    for (std::size_t i = 0; i < n; ++i) (plan.nodes[i].inputs.empty() ? generators : consumers).push_back(i);
    auto prepare = [&](std::size_t i) {
      const ScenarioNode& node = plan.nodes[i];
      for (std::size_t p = 0; p < node.type->output_count(); ++p) {
        data.outputs[i].emplace_back(node.type->output(p).kind);
        if (folder) data.outputs[i].back().spool = make_spool(folder, std::to_string(i) + "_" + std::to_string(p));
      }
      sources[i] = registry.create_as<MeasurementSource>(*node.type, node.name);
      check_status(node.name, "configure", plugin_call(node.type, node.name, "configure", [&] { return sources[i]->configure(node.params); }));
      reporters[i] = std::make_unique<EngineReporter>(data.reports[i]);
      RunContext ctx{node.name, node.seed, t_end, plan.config_dir, reporters[i].get()};
      check_status(node.name, "start", plugin_call(node.type, node.name, "start", [&] { return sources[i]->start(ctx); }));
      started[i] = 1;
    };
    for (std::size_t i : generators) {
      prepare(i);
      const ScenarioNode& node = plan.nodes[i];
      RecordingEmitter out(node.name, *node.type, data.outputs[i], data.reports[i], held, plan.max_samples);
      check_status(node.name, "generate", plugin_call(node.type, node.name, "generate", [&] { return sources[i]->generate(out); }));
      check_status(node.name, "finish", plugin_call(node.type, node.name, "finish", [&] { return sources[i]->finish(out); }));
      for (Stream& s : data.outputs[i]) s.seal();
    }
    Timestamp t0 = std::numeric_limits<Timestamp>::max();
    for (std::size_t i : generators)
      for (const auto& s : data.outputs[i])
        if (!s.empty()) t0 = std::min(t0, s.first_time());
    data.t0 = t0 == std::numeric_limits<Timestamp>::max() ? 0 : t0;
    // duration_s <= kMaxSeconds (declared): 1e16 ns; a file clock near int64's end saturates instead of wrapping.
    const Timestamp span = cropping ? from_seconds(plan.duration_s) : 0;
    const Timestamp t_max = cropping && data.t0 <= std::numeric_limits<Timestamp>::max() - span
                                ? data.t0 + span
                                : std::numeric_limits<Timestamp>::max();
    if (cropping)
      for (std::size_t i : generators) crop(data.outputs[i], t_max);
    std::vector<bool> ran(n, false);
    for (std::size_t i : generators) ran[i] = true;
    if (release_unread) release_finished(plan, ran, data);

    // Consumers in dependency order (the plan is sorted so that inputs come first); with threads > 1, a node
    // runs as soon as the nodes it reads have run (a simulated IMU beside the camera chain). Each node writes
    // only its own streams, report and instance; what they share is the sample count (atomic) and, under `mutex`
    // below, the release of finished streams and the schedule.
    auto consume_all = [&](std::size_t i) {
      prepare(i);
      const ScenarioNode& node = plan.nodes[i];
      RecordingEmitter out(node.name, *node.type, data.outputs[i], data.reports[i], held, plan.max_samples);
      std::vector<std::unique_ptr<StreamReader>> ins;
      for (const auto& c : node.inputs) ins.push_back(std::make_unique<StreamReader>(data.stream(c)));
      while (true) {  // k-way merge by time, ties in input-port order
        int best = -1;
        Timestamp best_t = 0;
        for (std::size_t k = 0; k < ins.size(); ++k) {
          if (ins[k]->done()) continue;
          const Timestamp t = ins[k]->time();
          if (best < 0 || t < best_t) {
            best = static_cast<int>(k);
            best_t = t;
          }
        }
        if (best < 0) break;
        StreamReader& in = *ins[static_cast<std::size_t>(best)];
        check_status(node.name, "consume",
                     plugin_call(node.type, node.name, "consume", [&] { return sources[i]->consume(best, in.sample(), out); }));
        in.next();
      }
      ins.clear();
      check_status(node.name, "finish", plugin_call(node.type, node.name, "finish", [&] { return sources[i]->finish(out); }));
      for (Stream& s : data.outputs[i]) s.seal();
      if (cropping) crop(data.outputs[i], t_max);
    };
    const auto mark_ran = [&](std::size_t i) {
      ran[i] = true;
      if (release_unread) release_finished(plan, ran, data);
    };
    if (threads <= 1 || consumers.size() <= 1) {
      for (std::size_t i : consumers) {
        consume_all(i);
        mark_ran(i);
      }
    } else {
      // waiting[i]: inputs of node i not yet run. The lowest ready index runs first; after a failure no node
      // starts, and the failure of the lowest index is the one thrown, as the serial order would have thrown it.
      std::vector<int> waiting(n, 0);
      for (std::size_t i : consumers)
        for (const auto& c : plan.nodes[i].inputs)
          if (!ran[static_cast<std::size_t>(c.node)]) ++waiting[i];
      std::set<std::size_t> ready;
      for (std::size_t i : consumers)
        if (waiting[i] == 0) ready.insert(i);
      std::size_t left = consumers.size(), running = 0;
      std::vector<std::exception_ptr> failures(n);
      bool failed = false;
      std::mutex mutex;
      std::condition_variable changed;
      auto worker = [&] {
        std::unique_lock<std::mutex> lock(mutex);
        while (true) {
          changed.wait(lock, [&] { return failed || left == 0 || !ready.empty() || running == 0; });
          if (failed || left == 0 || ready.empty()) break;  // ready empty and nothing running: nothing can come
          const std::size_t i = *ready.begin();
          ready.erase(ready.begin());
          ++running;
          lock.unlock();
          std::exception_ptr failure;
          try {
            consume_all(i);
          } catch (...) {
            failure = std::current_exception();
          }
          lock.lock();
          --running;
          if (failure) {
            failures[i] = failure;
            failed = true;
          } else {
            --left;
            mark_ran(i);
            for (std::size_t k : consumers)
              for (const auto& c : plan.nodes[k].inputs)
                if (static_cast<std::size_t>(c.node) == i && --waiting[k] == 0) ready.insert(k);
          }
          changed.notify_all();
        }
      };
      std::vector<std::thread> pool;
      for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
      worker();
      for (auto& t : pool) t.join();
      for (const auto& f : failures)
        if (f) std::rethrow_exception(f);
    }
    check_reference_overlap(plan, data);
    check_imu_gaps(plan, data);
  } catch (...) {
    stop_all();
    throw;
  }
  stop_all();
  return data;
}

}  // namespace slvnav::engine
