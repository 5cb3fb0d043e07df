// pose_degrader: see pose_degrader.hpp.
#include <slvnav_pose_aiding/pose_degrader.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace slvnav::pose_aiding {

Status PoseDegrader::configure(const Params& params) {
  const std::vector<double>& att = params.reals("attitude_noise");
  const std::vector<double>& pos = params.reals("position_noise");
  attitude_sigma_ = Vec3(att[0], att[1], att[2]);
  position_sigma_ = Vec3(pos[0], pos[1], pos[2]);
  decimation_ = params.integer("decimation");
  const double rate = params.real("rate");
  if (rate > 0.0 && decimation_ > 1) {
    return Status::error("rate_hz = " + std::to_string(rate) + " and decimation = " + std::to_string(decimation_) +
                         " both select samples; give one of them (decimation: every n-th sample, exact on the "
                         "input's own sample times; rate_hz: the sample nearest to each tick)");
  }
  rate_period_ = rate > 0.0 ? from_seconds(1.0 / rate) : 0;  // rate_hz <= 1e6 (declared): at least 1000 ns
  dropout_probability_ = params.real("dropout_probability");
  const Status windows = read_time_windows(params, "dropout_windows", windows_);
  if (!windows) return windows;
  latency_ = from_seconds(params.real("latency"));
  return Status::ok();
}

Status PoseDegrader::start(const RunContext& context) {
  attitude_noise_.reseed(stream_seed(context.seed, "attitude_noise"));
  position_noise_.reseed(stream_seed(context.seed, "position_noise"));
  dropouts_.reseed(stream_seed(context.seed, "dropouts"));
  reporter_ = context.reporter;
  have_first_ = false;
  have_pending_ = false;
  index_ = 0;
  next_tick_ = 0;
  counters_ = PoseDegraderCounters{};
  return Status::ok();
}

void PoseDegrader::degrade_and_emit(const PoseSample& in, Emitter& out) {
  // Draw everything first, whatever happens to the sample (header: independent streams).
  Vec3 n_att, n_pos;
  for (int i = 0; i < 3; ++i) n_att(i) = attitude_sigma_(i) * attitude_noise_.next();
  for (int i = 0; i < 3; ++i) n_pos(i) = position_sigma_(i) * position_noise_.next();
  const double u = dropouts_.uniform01();

  const Timestamp since_first = in.t - t_first_;
  for (const auto& w : windows_) {
    if (since_first >= w.first && since_first < w.second) {
      ++counters_.dropouts_window;
      return;
    }
  }
  // u in [0, 1): probability 0 never drops, probability 1 always does.
  if (u < dropout_probability_) {
    ++counters_.dropouts_random;
    return;
  }
  PoseSample s;
  s.t = in.t + latency_;
  s.C_bw = so3_exp(n_att) * in.C_bw;  // a product of two rotations: orthonormal to rounding, nothing accumulates
  s.p_w = in.p_w + n_pos;
  s.flags = 0;  // pose only: the input's velocity, rates and biases are not what a motion-capture link delivers
  ++counters_.samples_out;
  out.emit(0, s);
}

Status PoseDegrader::consume(int input_port, const Sample& sample, Emitter& out) {
  const PoseSample* in = std::get_if<PoseSample>(&sample);
  if (input_port != 0 || in == nullptr) {
    return Status::error("pose_degrader: expected a pose sample on input port 'pose', got a " +
                         std::string(kind_name(kind_of(sample))) + " sample on port " + std::to_string(input_port));
  }
  ++counters_.samples_in;
  if (!have_first_) {
    have_first_ = true;
    t_first_ = in->t;
  }
  t_last_ = in->t;
  if (rate_period_ == 0) {
    if (index_++ % decimation_ == 0) {
      degrade_and_emit(*in, out);
    } else {
      ++counters_.samples_decimated;
    }
    return Status::ok();
  }
  // Rate mode: each tick takes the nearer of the two input samples around it (this one and the pending one).
  bool selected = false;
  while (!selected) {
    const Timestamp tick = t_first_ + next_tick_ * rate_period_;
    if (in->t < tick) break;
    Timestamp t_selected;
    if (have_pending_ && tick - pending_.t <= in->t - tick) {
      degrade_and_emit(pending_, out);
      have_pending_ = false;
      t_selected = pending_.t;
    } else {
      degrade_and_emit(*in, out);
      selected = true;
      t_selected = in->t;
    }
    // This tick is served; a sample serves one tick at most, so ticks it already passed are skipped too.
    next_tick_ = std::max(next_tick_ + 1, (t_selected - t_first_) / rate_period_ + 1);
  }
  // A pending sample still unselected is farther than this one from every tick to come.
  if (have_pending_) ++counters_.samples_decimated;
  have_pending_ = !selected;
  if (have_pending_) pending_ = *in;
  return Status::ok();
}

Status PoseDegrader::finish(Emitter& out) {
  (void)out;
  if (have_pending_) ++counters_.samples_decimated;  // no tick before the stream's end is nearer to it
  have_pending_ = false;
  if (reporter_ != nullptr) {
    reporter_->count("samples_in", counters_.samples_in);
    reporter_->count("samples_decimated", counters_.samples_decimated);
    reporter_->count("dropouts_random", counters_.dropouts_random);
    reporter_->count("dropouts_window", counters_.dropouts_window);
    reporter_->count("samples_out", counters_.samples_out);
    for (std::size_t i = 0; i < windows_.size(); ++i) {
      if (!have_first_ || windows_[i].first > t_last_ - t_first_) {
        reporter_->warn("dropout window " + std::to_string(i) + " starts at " + std::to_string(to_seconds(windows_[i].first)) +
                        " s, after the last input sample (" +
                        std::to_string(have_first_ ? to_seconds(t_last_ - t_first_) : 0.0) + " s): it drops nothing");
      }
    }
  }
  return Status::ok();
}

}  // namespace slvnav::pose_aiding
