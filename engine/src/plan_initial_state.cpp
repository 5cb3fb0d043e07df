// A method's `initial_state:` and its rest-segment options (plan_context.hpp, rest_init.hpp).
#include "plan_context.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>

namespace slvnav::engine {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

const ParamSpec kInit[] = {
    {"from", ParamType::kString, "", "", 0, 0, 0, nullptr, "pose channel (default: the reference)"},
    {"attitude", ParamType::kRealVector, "deg", "", -360, 360, 3, nullptr, "explicit roll, pitch, yaw"},
    {"velocity", ParamType::kRealVector, "m_s", "", kNoMin, kNoMax, 3, nullptr, "explicit, world frame"},
    {"position", ParamType::kRealVector, "m", "", kNoMin, kNoMax, 3, nullptr, "explicit, world frame"},
    {"attitude_error", ParamType::kRealVector, "deg", "[0, 0, 0]", -180, 180, 3, nullptr, "phi, world frame"},
    {"velocity_error", ParamType::kRealVector, "m_s", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr, "world frame"},
    {"position_error", ParamType::kRealVector, "m", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr, "world frame"},
    {"bias", ParamType::kChoice, "", "zero", 0, 0, 0, "zero|reference|rest|given", "initial IMU bias estimate"},
    {"gyro_bias", ParamType::kRealVector, "rad_s", "", kNoMin, kNoMax, 3, nullptr,
     "bias: given: the gyro bias, body frame (the propagator subtracts it from the readings)"},
    {"accel_bias", ParamType::kRealVector, "m_s2", "", kNoMin, kNoMax, 3, nullptr,
     "bias: given: the accelerometer bias, body frame (subtracted likewise)"},
    {"roll_pitch", ParamType::kChoice, "", "pose", 0, 0, 0, "pose|rest",
     "initial roll and pitch: the pose's, or levelled on the rest segment (the heading stays the pose's)"},
    {"imu_noise", ParamType::kChoice, "", "propagator", 0, 0, 0, "propagator|rest|file",
     "the propagator's noise parameters, the rest segment's white-noise densities, or a Kalibr / EuRoC IMU file's"},
    {"imu_noise_file", ParamType::kPath, "", "", 0, 0, 0, nullptr,
     "imu_noise: file: a Kalibr imu.yaml or EuRoC imu0/sensor.yaml (noise densities and bias random walks)"},
    {"imu_noise_inflation", ParamType::kReal, "", "1", 0.01, 1000, 0, nullptr,
     "imu_noise: file: factor on the file's two noise densities (vibration a datasheet does not know)"},
    // A map, checked on its own (RestReader); declared here so that a misspelt key is told about it.
    {"rest", ParamType::kString, "", "", 0, 0, 0, nullptr, "rest-segment detection parameters"},
};

const ParamSpec kRest[] = {
    {"window", ParamType::kReal, "s", "0.25", 0.005, 60, 0, nullptr, "length of the test windows"},
    {"gyro_threshold", ParamType::kReal, "deg_s", "2", 1e-3, 1000, 0, nullptr,
     "a window whose mean rate leaves the rest's mean by more ends the rest"},
    {"accel_threshold", ParamType::kReal, "m_s2", "0.2", 1e-4, 100, 0, nullptr,
     "a window whose mean specific force leaves the rest's mean by more ends the rest"},
    {"min_duration", ParamType::kReal, "s", "1", 0, 1e6, 0, nullptr, "a shorter rest is refused"},
    {"max_duration", ParamType::kReal, "s", "0", 0, 1e6, 0, nullptr, "use at most this much (0 = all of it)"},
    {"noise_inflation", ParamType::kReal, "", "1", 0.01, 1000, 0, nullptr,
     "factor on the rest's noise densities given to the propagator (imu_noise: rest)"},
    {"gravity", ParamType::kChoice, "", "propagator", 0, 0, 0, "propagator|rest",
     "g from the propagator's model (the vertical accelerometer bias is |f| - g), or g = |f| (no vertical bias)"},
};

/// The rest-segment options of initial_state (rest_init.hpp): bias / roll_pitch / imu_noise: rest and the `rest`
/// map. What the engine will hand to or read from the propagator must be declared by its type (by name, SI):
/// gyro_arw and accel_white (imu_noise: rest), gravity and gravity_constant (rest.gravity: rest), its gravity
/// model (latitude, reference_height, gravity, gravity_constant; for bias: rest with rest.gravity: propagator).
class RestReader {
 public:
  RestReader(PlanContext& cx, const std::string& where, const ConfigNode* init, const ConfigNode::Entry* rest_entry)
      : cx_(cx), where_(where), init_(init), rest_entry_(rest_entry) {}

  void read(const Params& p, MethodSpec& spec) {
    InitialStateSpec& is = spec.initial;
    is.bias_from_rest = p.has("bias") && p.text("bias") == "rest";
    is.roll_pitch_from_rest = p.has("roll_pitch") && p.text("roll_pitch") == "rest";
    is.imu_noise_from_rest = p.has("imu_noise") && p.text("imu_noise") == "rest";
    const ConfigNode* rest = rest_entry_ ? &rest_entry_->value : nullptr;
    if (rest != nullptr && !rest->is_map() && !rest->is_null()) {
      cx_.diag.error(rest->mark, where_ + ": initial_state.rest must be a map of rest-segment parameters (" +
                                     std::string(rest->kind_name()) + " given)");
      rest = nullptr;
    }
    const Params r = cx_.params(rest, rest ? rest->mark : (init_ ? init_->mark : Mark{}),
                                where_ + " initial_state.rest", kRest, std::size(kRest));
    if (rest_entry_ != nullptr && !is.uses_rest())
      cx_.diag.error(rest_entry_->key_mark, where_ + ": initial_state.rest is given, but nothing uses it (set bias, "
                                                     "roll_pitch or imu_noise to 'rest')");
    if (!is.uses_rest()) return;
    detection(r, rest ? rest->mark : init_->mark, is);
    if (is.gravity_from_rest && !is.bias_from_rest)
      cx_.diag.error(rest->find("gravity")->mark,
                     where_ + ": initial_state.rest.gravity 'rest' takes g = |mean f|, which only means something "
                              "with bias: rest (the bias along gravity is then zero); use gravity: propagator");
    if (spec.propagator != nullptr) propagator_declares(*spec.propagator, rest, is);  // else reported already
  }

 private:
  void detection(const Params& r, const Mark& rest_mark, InitialStateSpec& is) {
    RestDetectionConfig& c = is.rest;
    if (r.has("window")) c.window_s = r.real("window");
    if (r.has("gyro_threshold")) c.gyro_threshold = r.real("gyro_threshold");
    if (r.has("accel_threshold")) c.accel_threshold = r.real("accel_threshold");
    if (r.has("min_duration")) c.min_duration_s = r.real("min_duration");
    if (r.has("max_duration")) c.max_duration_s = r.real("max_duration");
    if (r.has("noise_inflation")) is.noise_inflation = r.real("noise_inflation");
    is.gravity_from_rest = r.has("gravity") && r.text("gravity") == "rest";
    // The statistics need two whole windows (a scatter between windows); a rest of one window has none.
    if (c.min_duration_s < 2.0 * c.window_s - 1e-12)
      cx_.diag.error(rest_mark, where_ + ": initial_state.rest: min_duration_s = " + num(c.min_duration_s) +
                                    " is shorter than two windows (window_s = " + num(c.window_s) + ")");
    if (c.max_duration_s > 0 && c.max_duration_s < c.min_duration_s)
      cx_.diag.error(rest_mark, where_ + ": initial_state.rest: max_duration_s = " + num(c.max_duration_s) +
                                    " is below min_duration_s = " + num(c.min_duration_s) + " (0 = no limit)");
  }

  /// Whether propagator type `prop` declares a parameter `name` of `type` (and, for a choice, the word `word`).
  static bool declares(const PluginType& prop, const char* name, ParamType type, const char* word = nullptr) {
    for (std::size_t i = 0; i < prop.param_count(); ++i) {
      const ParamSpec& ps = prop.params()[i];
      if (std::string(ps.name) == name && ps.type == type)
        return word == nullptr || (ps.choices != nullptr && choice_index(ps.choices, word) >= 0);
    }
    return false;
  }

  void propagator_declares(const PluginType& prop, const ConfigNode* rest, const InitialStateSpec& is) {
    const std::string type = "propagator type '" + prop.type_name + "'";
    if (is.imu_noise_from_rest)
      for (const char* name : {"gyro_arw", "accel_white"})
        if (!declares(prop, name, ParamType::kReal))
          cx_.diag.error(init_->find("imu_noise")->mark,
                         where_ + ": initial_state.imu_noise 'rest' replaces the propagator's white-noise densities "
                                  "'gyro_arw' and 'accel_white', but " + type + " declares no real parameter '" +
                             name + "'");
    if (is.gravity_from_rest && !(declares(prop, "gravity", ParamType::kChoice, "constant") &&
                                  declares(prop, "gravity_constant", ParamType::kReal)))
      cx_.diag.error(rest->find("gravity")->mark,
                     where_ + ": initial_state.rest.gravity 'rest' sets the propagator's 'gravity' to constant and "
                              "'gravity_constant' to |mean f|, but " + type + " declares no such parameters");
    if (is.bias_from_rest && !is.gravity_from_rest && !declares(prop, "latitude", ParamType::kReal) &&
        !declares(prop, "gravity_constant", ParamType::kReal))
      cx_.diag.error(init_->find("bias")->mark,
                     where_ + ": initial_state.bias 'rest' needs the magnitude of gravity to separate the "
                              "accelerometer bias along it, but " + type + " declares no gravity model (latitude, "
                              "gravity_constant); set initial_state.rest.gravity: rest (g = |mean f|)");
  }

  PlanContext& cx_;
  const std::string& where_;
  const ConfigNode* init_;
  const ConfigNode::Entry* rest_entry_;
};

/// bias: given and its two vectors, which mean nothing without it.
void given_bias(PlanContext& cx, const ConfigNode* init, const Params& p, const std::string& where,
                InitialStateSpec& initial) {
  const bool given = p.has("bias") && p.text("bias") == "given";
  for (const char* key : {"gyro_bias_rad_s", "accel_bias_m_s2"}) {
    const ConfigNode::Entry* e = init ? init->find_entry(key) : nullptr;
    if (e != nullptr && !given)
      cx.diag.error(e->key_mark, where + ": initial_state." + key + " is given, but initial_state.bias is '" +
                                     (p.has("bias") ? p.text("bias") : std::string("zero")) + "'; set bias: given");
  }
  if (!given) return;
  if (!p.has("gyro_bias") || !p.has("accel_bias")) {
    cx.diag.error(init->find("bias")->mark,
                  where + ": initial_state.bias 'given' needs gyro_bias_rad_s and accel_bias_m_s2 (body frame)");
    return;
  }
  initial.bias_given = true;
  initial.gyro_bias = Vec3(p.reals("gyro_bias").data());
  initial.accel_bias = Vec3(p.reals("accel_bias").data());
}

/// imu_noise: file. A Kalibr imu.yaml or an EuRoC sensor.yaml gives four continuous-time figures (SI):
/// gyroscope_noise_density (rad/s/sqrt(Hz)), gyroscope_random_walk (rad/s^2/sqrt(Hz)), accelerometer_noise_density
/// ((m/s^2)/sqrt(Hz)), accelerometer_random_walk ((m/s^3)/sqrt(Hz)). The densities become the propagator's
/// gyro_arw and accel_white (times imu_noise_inflation); a random walk rw drives the propagator's first-order
/// Markov bias of correlation time tau with the same PSD, q = 2 sigma^2 / tau = rw^2, so its steady-state sigma is
/// rw sqrt(tau / 2) (the Markov bias is the random walk, bounded after tau). The values are put into the method's
/// propagator parameters here, so that `validate` checks them against the declarations like any other value.
class NoiseFileReader {
 public:
  NoiseFileReader(PlanContext& cx, const ConfigNode& method, const std::string& where, MethodSpec& spec)
      : cx_(cx), method_(method), where_(where), spec_(spec) {}

  void read(const ConfigNode* init, const Params& p) {
    const bool file = p.has("imu_noise") && p.text("imu_noise") == "file";
    for (const char* key : {"imu_noise_file", "imu_noise_inflation"}) {
      const ConfigNode::Entry* e = init ? init->find_entry(key) : nullptr;
      if (e != nullptr && !file)
        cx_.diag.error(e->key_mark, where_ + ": initial_state." + key + " is given, but initial_state.imu_noise is "
                                             "not 'file'");
    }
    if (!file) return;
    if (!p.has("imu_noise_file")) {
      cx_.diag.error(init->find("imu_noise")->mark,
                     where_ + ": initial_state.imu_noise 'file' needs imu_noise_file (a Kalibr / EuRoC IMU yaml)");
      return;
    }
    InitialStateSpec::NoiseFile nf;
    nf.path = p.text("imu_noise_file");
    nf.inflation = p.real("imu_noise_inflation");
    const ConfigNode doc = load(nf.path);
    if (doc.is_null()) return;  // reported
    const bool ok = number(doc, "gyroscope_noise_density", nf.gyro_noise_density) &
                    number(doc, "gyroscope_random_walk", nf.gyro_random_walk) &
                    number(doc, "accelerometer_noise_density", nf.accel_noise_density) &
                    number(doc, "accelerometer_random_walk", nf.accel_random_walk);
    if (!ok || spec_.propagator == nullptr) return;
    const Mark& at = init->find("imu_noise_file")->mark;
    set(at, "gyro_arw", nf.gyro_noise_density * nf.inflation);
    set(at, "accel_white", nf.accel_noise_density * nf.inflation);
    double tau_g = 0.0, tau_a = 0.0;
    if (read_declared(at, "gyro_markov_tau", tau_g))
      set(at, "gyro_markov_sigma", nf.gyro_random_walk * std::sqrt(tau_g / 2.0));
    if (read_declared(at, "accel_markov_tau", tau_a))
      set(at, "accel_markov_sigma", nf.accel_random_walk * std::sqrt(tau_a / 2.0));
    spec_.initial.imu_noise_file = nf;
  }

 private:
  /// The file as a tree; OpenCV's "%YAML:1.0" first line (EuRoC's files have it) is not YAML 1.2 and becomes a
  /// comment, so that every line keeps its number.
  ConfigNode load(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) {
      cx_.diag.error(Mark{std::make_shared<const std::string>(path)}, "cannot read the IMU noise file");
      return {};
    }
    if (text.rfind("%YAML:", 0) == 0) text.insert(0, "#");
    ConfigNode doc = parse_config_text(text, path, cx_.diag);
    if (!doc.is_null() && !doc.is_map()) {
      cx_.diag.error(doc.mark, "an IMU noise file must be a map (Kalibr imu.yaml / EuRoC sensor.yaml)");
      return {};
    }
    return doc;
  }

  bool number(const ConfigNode& doc, const char* key, double& out) {
    const ConfigNode* v = doc.find(key);
    if (v == nullptr) {
      cx_.diag.error(doc.mark, std::string("IMU noise file: no '") + key + "' (Kalibr / EuRoC names, SI units)");
      return false;
    }
    char* end = nullptr;
    out = v->is_scalar() ? std::strtod(v->scalar.c_str(), &end) : 0.0;
    if (!v->is_scalar() || v->scalar.empty() || *end != '\0' || !std::isfinite(out) || out < 0) {
      cx_.diag.error(v->mark, std::string(key) + ": expected a number >= 0 (SI)");
      return false;
    }
    return true;
  }

  const ParamSpec* declared(const Mark& at, const char* name) {
    const PluginType& prop = *spec_.propagator;
    for (std::size_t i = 0; i < prop.param_count(); ++i)
      if (std::string(prop.params()[i].name) == name && prop.params()[i].type == ParamType::kReal)
        return &prop.params()[i];
    cx_.diag.error(at, where_ + ": initial_state.imu_noise 'file' sets the propagator's '" + name + "', but " +
                           "propagator type '" + prop.type_name + "' declares no real parameter of that name");
    return nullptr;
  }

  bool read_declared(const Mark& at, const char* name, double& si) {
    if (declared(at, name) == nullptr || !spec_.propagator_params.has(name)) return false;
    si = spec_.propagator_params.real(name);
    return true;
  }

  /// Puts an SI value into the propagator's parameters, inside its declared bounds, unless the method's YAML sets
  /// that parameter itself (two sources for one value: refused, not silently overwritten).
  void set(const Mark& at, const char* name, double si) {
    const ParamSpec* ps = declared(at, name);
    if (ps == nullptr) return;
    const std::string key = param_key(*ps);
    const ConfigNode* params = method_.find("propagator") ? method_.find("propagator")->find("params") : nullptr;
    if (const ConfigNode::Entry* own = params ? params->find_entry(key) : nullptr) {
      cx_.diag.error(own->key_mark, where_ + ": propagator " + key + " is set here and by initial_state.imu_noise "
                                             "'file' (" + at.str() + "); keep one");
      return;
    }
    double factor = 1.0;
    unit_to_si(ps->unit ? ps->unit : "", factor);
    if (!within_bounds(*ps, si / factor)) {
      cx_.diag.error(at, where_ + ": initial_state.imu_noise 'file' gives " + key + " = " + num(si / factor) +
                             ", outside the propagator's declaration: " + bounds_text(*ps, key));
      return;
    }
    spec_.propagator_params.set(name, si);
  }

  PlanContext& cx_;
  const ConfigNode& method_;
  const std::string& where_;
  MethodSpec& spec_;
};

/// An initial state written in the YAML: all three parts, no pose channel.
void explicit_state(PlanContext& cx, const ConfigNode& init, const Params& p, const std::string& where,
                    InitialStateSpec& initial) {
  if (!(p.has("attitude") && p.has("velocity") && p.has("position"))) {
    cx.diag.error(init.mark, where + ": an explicit initial_state needs attitude_deg, velocity_m_s and position_m");
  } else {
    initial.explicit_state = true;
    const Vec3 e(p.reals("attitude").data());
    initial.C_bw = dcm_from_euler(e.x(), e.y(), e.z());
    initial.v_w = Vec3(p.reals("velocity").data());
    initial.p_w = Vec3(p.reals("position").data());
  }
  if (const ConfigNode* from = init.find("from"))
    cx.diag.error(from->mark, where + ": initial_state.from has no meaning with an explicit state");
  if (p.has("bias") && p.text("bias") == "reference")
    cx.diag.error(init.mark, where + ": initial_state.bias 'reference' needs a pose channel, not an explicit state "
                                     "(give the biases with bias: given, gyro_bias_rad_s, accel_bias_m_s2)");
}

}  // namespace

SpecList initial_state_specs() { return {kInit, std::size(kInit)}; }
SpecList rest_specs() { return {kRest, std::size(kRest)}; }

void read_initial_state(PlanContext& cx, ScenarioReader& channels, const ConfigNode& method, const std::string& where,
                        MethodSpec& spec) {
  const ConfigNode* init = method.find("initial_state");
  // `rest` is a map of its own: the other keys are checked without it.
  const ConfigNode::Entry* rest_entry = init ? init->find_entry("rest") : nullptr;
  ConfigNode init_without_rest;
  if (rest_entry != nullptr) {
    init_without_rest = *init;
    auto& en = init_without_rest.entries;
    en.erase(std::remove_if(en.begin(), en.end(), [](const ConfigNode::Entry& x) { return x.key == "rest"; }), en.end());
  }
  const Params p = cx.params(rest_entry ? &init_without_rest : init, init ? init->mark : method.mark,
                             where + " initial_state", kInit, std::size(kInit));
  RestReader(cx, where, init, rest_entry).read(p, spec);
  given_bias(cx, init, p, where, spec.initial);
  NoiseFileReader(cx, method, where, spec).read(init, p);
  if (!channels.ordered()) return;
  InitialStateSpec& initial = spec.initial;
  if (p.has("attitude") || p.has("velocity") || p.has("position")) {
    explicit_state(cx, *init, p, where, initial);
  } else if (const ConfigNode* from = init ? init->find("from") : nullptr) {
    initial.from = channels.channel(*from, where + ": initial_state.from", SampleKind::kPose);
  } else {
    initial.from = cx.plan.reference;
  }
  if (p.has("attitude_error")) initial.attitude_error = Vec3(p.reals("attitude_error").data());
  if (p.has("velocity_error")) initial.velocity_error = Vec3(p.reals("velocity_error").data());
  if (p.has("position_error")) initial.position_error = Vec3(p.reals("position_error").data());
  initial.bias_from_reference = p.has("bias") && p.text("bias") == "reference";
}

}  // namespace slvnav::engine
