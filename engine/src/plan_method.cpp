// The `methods:` map of a configuration (plan_context.hpp): inheritance, propagator, filter, aiding entries, and
// the refusal of fusing the reference's own samples unannounced.
#include "plan_context.hpp"

#include <algorithm>

namespace slvnav::engine {

namespace {

using ChannelKey = std::pair<int, int>;  // (node, port) of plan.nodes

class MethodReader {
 public:
  MethodReader(PlanContext& cx, ScenarioReader& channels, const ConfigNode& methods)
      : cx_(cx), channels_(channels), methods_(methods), inheritance_(methods, cx.diag) {}

  void read() {
    for (const auto& e : methods_.entries)
      if (const std::optional<ConfigNode>& m = inheritance_.resolved(e)) method(e.key, *m);
  }

 private:
  void method(const std::string& name, const ConfigNode& m) {
    const std::string where = "method '" + name + "'";
    check_keys(m,
               {"pose_channel", "propagator", "imu", "initial_state", "filter", "time_update_interval_s", "aiding",
                "score_against_aiding_source", "description", "label"},
               where, cx_.diag);
    MethodSpec spec;
    spec.name = name;
    // The display name is the method's own: a method that inherits another is another method, and names itself.
    if (const ConfigNode* own = methods_.find(name); own != nullptr && own->find("label") != nullptr) {
      const ConfigNode& label = *own->find("label");
      if (!label.is_scalar() || label.scalar.empty())
        cx_.diag.error(label.mark, where + ": label: expected a display name (text) for figures and summary.json");
      else
        spec.label = label.scalar;
    }
    const ConfigNode* pose = m.find("pose_channel");
    const ConfigNode* prop = m.find("propagator");
    if ((pose != nullptr) == (prop != nullptr)) {
      cx_.diag.error(m.mark, where + ": give either 'pose_channel' (score a scenario pose channel) or 'propagator' "
                                     "(integrate an IMU channel), not " + std::string(pose ? "both" : "neither"));
      return;
    }
    if (pose != nullptr) {
      pose_method(m, *pose, where, spec);
    } else {
      if (!propagated_method(m, *prop, where, spec)) return;
    }
    cx_.plan.methods.push_back(std::move(spec));
  }

  /// A method that scores a scenario pose channel as it is.
  void pose_method(const ConfigNode& m, const ConfigNode& pose, const std::string& where, MethodSpec& spec) {
    spec.kind = MethodSpec::Kind::kPoseChannel;
    for (const char* k : {"imu", "initial_state", "filter", "aiding", "score_against_aiding_source"})
      if (const ConfigNode::Entry* x = m.find_entry(k))
        cx_.diag.error(x->key_mark, where + ": '" + k + "' has no meaning with 'pose_channel'");
    if (channels_.ordered()) spec.pose_channel = channels_.channel(pose, where + ": pose_channel", SampleKind::kPose);
  }

  /// A method that integrates an IMU channel, aided or not; false when it cannot be read at all (reported).
  bool propagated_method(const ConfigNode& m, const ConfigNode& prop, const std::string& where, MethodSpec& spec) {
    if (!prop.is_map()) {
      cx_.diag.error(prop.mark, where + ": 'propagator' must be a map {type, params}");
      return false;
    }
    PlanContext::TypedBlock p = cx_.typed_block(prop, Role::kPropagator, where + " propagator", {"type", "params"});
    spec.propagator = p.type;
    spec.propagator_params = std::move(p.params);
    spec.propagator_mark = p.mark;
    const ConfigNode* imu = m.find("imu");
    if (imu == nullptr) cx_.diag.error(m.mark, where + ": missing 'imu' (the IMU channel the propagator integrates)");
    else if (channels_.ordered()) spec.imu = channels_.channel(*imu, where + ": imu", SampleKind::kImu);

    read_initial_state(cx_, channels_, m, where, spec);

    if (const ConfigNode* tu = m.find("time_update_interval_s")) {
      static const ParamSpec kTu{"time_update_interval", ParamType::kReal, "s", "0.1", 1e-4, 3600, 0, nullptr, ""};
      const Params v = cx_.key(m, *tu, kTu, where);
      if (v.has("time_update_interval")) spec.time_update_interval_s = v.real("time_update_interval");
    }
    const ConfigNode* filter = m.find("filter");
    if (filter != nullptr && !filter->is_map()) {
      cx_.diag.error(filter->mark, where + ": 'filter' must be a map {type, params}");
    } else if (filter != nullptr) {
      PlanContext::TypedBlock f = cx_.typed_block(*filter, Role::kFilter, where + " filter", {"type", "params"});
      spec.filter = f.type;
      spec.filter_params = std::move(f.params);
      spec.filter_mark = f.mark;
    }
    const ConfigNode* aiding = m.find("aiding");
    if (aiding != nullptr && !aiding->is_sequence()) {
      cx_.diag.error(aiding->mark, where + ": 'aiding' must be a list of {channel, model, latency_s}");
      aiding = nullptr;
    }
    if (aiding != nullptr)
      for (const ConfigNode& a : aiding->items) aiding_entry(a, where, spec);
    aiding_against_reference(m, where, spec);
    if (filter != nullptr && (aiding == nullptr || aiding->items.empty()))
      cx_.diag.error(filter->mark, where + ": the filter has no measurement channel (add 'aiding:' entries, or "
                                           "remove the filter for an unaided method)");
    if (filter == nullptr && aiding != nullptr && !aiding->items.empty())
      cx_.diag.error(aiding->mark, where + ": aiding channels need a filter to fuse them (add 'filter:')");
    return true;
  }

  void aiding_entry(const ConfigNode& a, const std::string& where, MethodSpec& spec) {
    if (!a.is_map()) {
      cx_.diag.error(a.mark, where + ": each aiding entry must be a map {channel, model, latency_s}");
      return;
    }
    check_keys(a, {"channel", "model", "latency_s", "outages_s"}, where + " aiding entry", cx_.diag);
    AidingSpec aid;
    const ConfigNode* ch = a.find("channel");
    const ConfigNode* model = a.find("model");
    if (ch == nullptr) cx_.diag.error(a.mark, where + ": aiding entry without 'channel'");
    if (model == nullptr || !model->is_map()) {
      cx_.diag.error(model ? model->mark : a.mark,
                     where + ": aiding entry needs 'model: {type, params}' (measurement models: " +
                         join(cx_.registry.type_names(Role::kMeasurementModel)) + ")");
    } else {
      PlanContext::TypedBlock b =
          cx_.typed_block(*model, Role::kMeasurementModel, where + " aiding model", {"type", "params"});
      aid.model = b.type;
      aid.model_params = std::move(b.params);
      aid.model_mark = b.mark;
    }
    if (ch != nullptr && channels_.ordered()) {
      aid.channel_name = ch->is_scalar() ? ch->scalar : "";
      aid.channel_mark = ch->mark;
      std::optional<SampleKind> want;
      if (aid.model) want = aid.model->input(0).kind;
      aid.channel = channels_.channel(*ch, where + ": aiding channel", want);
    }
    if (const ConfigNode* lat = a.find("latency_s")) {
      static const ParamSpec kLat{"latency", ParamType::kReal, "s", "0", 0, 10, 0, nullptr, ""};
      const Params p = cx_.key(a, *lat, kLat, where);
      if (p.has("latency")) aid.latency_s = p.real("latency");
    }
    if (const ConfigNode* out = a.find("outages_s")) aid.outages_s = outages(a, *out, where);
    spec.aiding.push_back(std::move(aid));
  }

  /// `outages_s: [start, end, ...]` in seconds of the run.
  std::vector<std::pair<double, double>> outages(const ConfigNode& a, const ConfigNode& out, const std::string& where) {
    static const ParamSpec kOut{"outages", ParamType::kRealVector, "s", "", 0, kMaxSeconds, 0, nullptr, ""};
    std::vector<std::pair<double, double>> spans;
    const Params p = cx_.key(a, out, kOut, where);
    if (!p.has("outages")) return spans;
    const std::vector<double>& v = p.reals("outages");
    if (v.size() % 2 != 0) {
      cx_.diag.error(out.mark, "outages_s: expected pairs [start, end, ...], found " + std::to_string(v.size()) +
                                   " numbers");
      return spans;
    }
    for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
      if (v[i + 1] <= v[i]) cx_.diag.error(out.mark, "outages_s: outage " + std::to_string(i / 2) + " ends before it starts");
      spans.emplace_back(v[i], v[i + 1]);
    }
    return spans;
  }

  /// The channels whose samples `c` carries, each mapped to the channel it was reached from ({-1, -1} for `c`):
  /// `c` itself and, while the channels are poses, every pose input of the node that computes it, transitively.
  /// Why poses only: see MethodSpec::fuses_reference (a pose computed from a pose is a copy of its samples; an IMU or
  /// a structured-light frame computed from a pose is a synthesised measurement).
  std::map<ChannelKey, ChannelKey> pose_lineage(const ChannelRef& c) const {
    std::map<ChannelKey, ChannelKey> from;
    if (!c.valid()) return from;
    std::vector<ChannelKey> todo{{c.node, c.port}};
    from[todo.front()] = {-1, -1};
    while (!todo.empty()) {
      const ChannelKey k = todo.back();
      todo.pop_back();
      const ScenarioNode& n = cx_.plan.nodes[static_cast<std::size_t>(k.first)];
      if (n.type == nullptr || n.type->output(static_cast<std::size_t>(k.second)).kind != SampleKind::kPose) continue;
      for (std::size_t p = 0; p < n.inputs.size() && p < n.type->input_count(); ++p) {
        const ChannelRef& in = n.inputs[p];
        if (!in.valid() || n.type->input(p).kind != SampleKind::kPose) continue;
        const ChannelKey ik{in.node, in.port};
        if (from.emplace(ik, k).second) todo.push_back(ik);
      }
    }
    return from;
  }

  /// "'a' <- 'b' <- 'x'": the chain from the start of a lineage up to `x`.
  std::string lineage_text(const std::map<ChannelKey, ChannelKey>& from, ChannelKey x) const {
    std::vector<std::string> up;
    for (; x.first >= 0; x = from.at(x)) up.push_back("'" + cx_.plan.channel_name(ChannelRef{x.first, x.second}) + "'");
    std::string out;
    for (auto it = up.rbegin(); it != up.rend(); ++it) out += (out.empty() ? "" : " <- ") + *it;
    return out;
  }

  /// How an aiding channel carries the reference's samples ("" when it does not).
  std::string shares_reference(const AidingSpec& a) const {
    const ChannelRef& reference = cx_.plan.reference;
    const std::map<ChannelKey, ChannelKey> ref = pose_lineage(reference);
    const ChannelKey ref_key{reference.node, reference.port};
    const std::map<ChannelKey, ChannelKey> mine = pose_lineage(a.channel);
    // The channel both carry: the reference itself when the aiding channel derives from it, else the first shared.
    std::optional<ChannelKey> shared;
    if (mine.count(ref_key)) shared = ref_key;
    for (auto it = mine.begin(); !shared && it != mine.end(); ++it)
      if (ref.count(it->first)) shared = it->first;
    if (!shared) return "";
    if (*shared == ref_key && mine.at(ref_key).first < 0)
      return "it is the reference '" + cx_.plan.channel_name(reference) + "' itself";
    if (*shared == ref_key) return "it is computed from the reference: " + lineage_text(mine, ref_key);
    return "it and the reference come from the same samples: " + lineage_text(mine, *shared) + " and " +
           lineage_text(ref, *shared);
  }

  /// docs/architecture.md: the same samples are never fused and scored without the file saying so. Refuses an aiding
  /// channel that carries the reference's samples (MethodSpec::fuses_reference) unless the method sets
  /// `score_against_aiding_source: true`, and refuses that key where nothing needs it (it would mark honest scores).
  void aiding_against_reference(const ConfigNode& m, const std::string& where, MethodSpec& spec) {
    bool allowed = false;
    const ConfigNode* allow = m.find("score_against_aiding_source");
    if (allow != nullptr) {
      static const ParamSpec kAllow{"score_against_aiding_source", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
                                    "score against the samples the method fuses"};
      const Params p = cx_.key(m, *allow, kAllow, where);
      allowed = p.has("score_against_aiding_source") && p.boolean("score_against_aiding_source");
    }
    if (!channels_.ordered() || !cx_.plan.reference.valid()) return;
    const std::string ref_name = "'" + cx_.plan.channel_name(cx_.plan.reference) + "'";
    for (const AidingSpec& a : spec.aiding) {
      const std::string how = shares_reference(a);
      if (how.empty()) continue;
      if (!allowed) {
        cx_.diag.error(a.channel_mark,
                       where + ": aiding channel '" + a.channel_name + "' carries the samples of the reference " +
                           ref_name + " (" + how + "), so its errors against the reference would measure only what "
                           "was added to those samples, not the method's accuracy; set 'score_against_aiding_source: "
                           "true' in " + where + " to score it anyway (summary.json and the table then say so), or "
                           "score against an independent reference");
        continue;
      }
      if (!spec.fuses_reference) {
        spec.fuses_reference = true;
        spec.fused_reference_lineage = "aiding channel '" + a.channel_name + "': " + how;
      }
    }
    const bool all_resolved = std::all_of(spec.aiding.begin(), spec.aiding.end(),
                                          [](const AidingSpec& a) { return a.channel.valid(); });
    if (allowed && !spec.fuses_reference && all_resolved)  // an unresolved channel is reported already
      cx_.diag.error(allow->mark, where + ": score_against_aiding_source is true, but no aiding channel carries the "
                                          "samples of the reference " + ref_name + "; remove the key (it would mark "
                                          "independent scores as dependent)");
  }

  PlanContext& cx_;
  ScenarioReader& channels_;
  const ConfigNode& methods_;
  MethodInheritance inheritance_;
};

}  // namespace

MethodInheritance::MethodInheritance(const ConfigNode& methods, Diagnostics& diag) : methods_(methods), diag_(diag) {
  for (const auto& e : methods.entries) by_name_.emplace(e.key, &e);  // the first of a repeated key, as find_entry
}

const std::optional<ConfigNode>& MethodInheritance::resolved(const ConfigNode::Entry& e) {
  if (auto it = merged_.find(e.key); it != merged_.end()) return it->second;
  std::vector<const ConfigNode::Entry*> chain{&e};
  std::optional<ConfigNode> base;  // the merge of everything above the chain's last entry
  bool broken = false;
  for (;;) {
    const ConfigNode::Entry& cur = *chain.back();
    if (!cur.value.is_map()) {
      diag_.error(cur.value.mark, "method '" + cur.key + "' must be a map");
      broken = true;
      break;
    }
    const ConfigNode::Entry* inh = cur.value.find_entry("inherits");
    if (inh == nullptr) break;
    const ConfigNode::Entry* up = base_of(*inh);
    if (up == nullptr) {
      broken = true;
      break;
    }
    if (auto it = merged_.find(up->key); it != merged_.end()) {
      base = it->second;
      broken = !base;
      break;
    }
    if (std::find(chain.begin(), chain.end(), up) != chain.end()) {
      std::string path;
      for (const ConfigNode::Entry* c : chain) path += c->key + " -> ";
      diag_.error(up->key_mark, "inheritance cycle: " + path + up->key);
      broken = true;
      break;
    }
    chain.push_back(up);
  }
  if (broken) return merged_[e.key] = std::nullopt;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    ConfigNode own = (*it)->value;
    own.entries.erase(std::remove_if(own.entries.begin(), own.entries.end(),
                                     [](const ConfigNode::Entry& x) { return x.key == "inherits"; }),
                      own.entries.end());
    base = base ? merge_config(*base, own) : std::move(own);
    merged_[(*it)->key] = base;
  }
  return merged_[e.key];
}

/// The method an `inherits:` entry names; nullptr when there is none (reported).
const ConfigNode::Entry* MethodInheritance::base_of(const ConfigNode::Entry& inh) {
  if (!inh.value.is_scalar()) {
    diag_.error(inh.value.mark, "inherits: expected a method name");
    return nullptr;
  }
  const auto found = by_name_.find(inh.value.scalar);
  const ConfigNode::Entry* base = found == by_name_.end() ? nullptr : found->second;
  if (base == nullptr) {
    std::vector<std::string> names;
    for (const auto& m : methods_.entries) names.push_back(m.key);
    const std::string hint = closest_match(inh.value.scalar, names);
    diag_.error(inh.value.mark, "inherits: no method '" + inh.value.scalar + "'" +
                                       (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
  }
  return base;
}

void read_methods(PlanContext& cx, ScenarioReader& channels) {
  const ConfigNode* ms = cx.root.find("methods");
  if (ms == nullptr || !ms->is_map() || ms->entries.empty()) {
    cx.diag.error(ms ? ms->mark : cx.root.mark, "'methods' must be a non-empty map of methods");
    return;
  }
  MethodReader(cx, channels, *ms).read();
}

}  // namespace slvnav::engine
