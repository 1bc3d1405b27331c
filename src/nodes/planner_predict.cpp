// The planner's predictor: each features_t puts the part into the robot base and feeds the vision-only
// SE(3) filter and, for (15b), one point filter per taught feature; with the conveyor's encoder, the
// part's pose on the belt too, carried by the belt's measured travel. Out: the part's pose in R at any
// time (PlannerNode::predicted_X_RW), which the state machine and the loop equations use.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "vgrip/msgs/convert.hpp"
#include "planner_time.hpp"
#include "vgrip/nodes/planner_node.hpp"

namespace vgrip::nodes {

using namespace planner_time;

namespace {
constexpr double kMovingMps = 0.02;  // a part moving faster than this: carried (two samples' noise is some 1 cm/s)
}  // namespace

PointFilterConfig PlannerNodeConfig::belt_point_filter() {
  PointFilterConfig c;
  c.process_sigma = 0.005;  // a belt runs steadily: little process noise, long memory
  c.measurement_sigma = 0.3e-3;
  return c;
}

PoseFilterConfig PlannerNodeConfig::belt_pose_filter() {
  PoseFilterConfig c;
  c.position = belt_point_filter();
  c.rotation_sigma = 2e-3;
  c.angular_process_sigma = 0.02;
  c.initial_angular_velocity_sigma = 0.1;  // a belt carries parts without turning them, unless they show it
  return c;
}

void PlannerNode::on_conveyor(const conveyor_t& m) {
  const BeltReject r = belt_.add(seconds(m.utime), m.position_counts, m.counts_per_m,
                                 Vec3(m.direction_R[0], m.direction_R[1], m.direction_R[2]));
  if (r != BeltReject::None)
    health_.event(to_string(r), "encoder sample seq " + std::to_string(m.seq) + " (" + std::to_string(m.position_counts) +
                                    " counts) refused; the prediction goes on without the samples refused");
}

void PlannerNode::update_belt_use(double t) {
  const bool use = cfg_.use_encoder && belt_.active(t) && pose_on_belt_epoch_ == belt_.epoch() &&
                   on_belt_X_BW(t);
  if (use == using_belt_) return;
  using_belt_ = use;
  // Falling back mid-track is said (the first time logged, every time counted); not having an encoder is not.
  if (!use && have_meas_)
    health_.event("encoder_lost", belt_.active(t) ? "the belt's encoder restarted its count: vision alone until the part is measured again"
                                                  : "no usable encoder sample for " + std::to_string(std::lround(cfg_.belt.max_gap_s * 1e3)) + " ms: vision alone");
}

void PlannerNode::on_features(const features_t& m) {
  const auto t0 = Clock::now();
  const double t = seconds(m.utime);
  // From GRIP on the approach is blind by design: the cameras come closer than their working range and
  // the part leaves their view, and a biased last measurement would corrupt the velocity that carries the
  // prediction to the grasp. The predictor keeps what TRACK taught it.
  const bool listening = state_ == State::Search || state_ == State::Track || state_ == State::Hold;
  const bool good = m.has_pose && m.status == features_t::STATUS_OK && m.quality >= cfg_.min_quality;
  last_features_utime_ = m.utime;  // the tracker is alive, whatever it saw
  // (In LIFT the planner streams nothing without arm status, and the arm's own TRACK watchdog stops it.)
  const bool following = state_ == State::Track || state_ == State::Grip || state_ == State::Closing;
  const std::int64_t status_gap_us = since_us(m.utime, last_status_utime_);
  if (following && status_gap_us > us(cfg_.max_status_age_s)) {
    return watchdog_hold("watchdog: no arm status for " + std::to_string(status_gap_us / 1000) +
                         " ms: arm told to stop, held");
  }
  if (!listening) return;
  // Identical parts side by side: the tracker names each instance (track_id). In SEARCH the planner picks
  // one (choose_instance) and then keeps to it: another's features are no measurement of this part. A pair
  // with no instance at all (track 0) is none of any.
  if (m.track_id != 0 && track_ == 0 && state_ == State::Search) return choose_instance(m, good, t0);
  if (m.track_id != 0 && track_ != 0 && m.track_id != track_) {
    // The tracker lost this part's track and began another where the part is predicted (a gap longer
    // than it bridges, or the tracker restarted): the same part, under a new name.
    const Transform X_RW = part_in_base(m);
    const std::optional<Transform> X = good && have_meas_ && since_us(m.utime, track_utime_) >= us(cfg_.rebind_after_s)
                                           ? filtered_X_RW(t) : std::nullopt;
    if (!X || (X->translation() - X_RW.translation()).norm() > cfg_.rebind_m) return;
    health_.event("track_continued", "the tracker's track " + std::to_string(track_) + " continued as track " + std::to_string(m.track_id));
    track_ = m.track_id;
  }
  if (!good) {
    good_in_row_ = 0;
    return;
  }
  measure(m, t0);
}

Transform PlannerNode::part_in_base(const features_t& m) const {
  return msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FC1 * msgs::from_lcm(m.X_C1W, "X_C1W");
}

void PlannerNode::choose_instance(const features_t& m, bool good, Clock::time_point t0) {
  // Instances not seen lately are gone (or were never good enough).
  for (auto it = candidates_.begin(); it != candidates_.end();)
    it = since_us(m.utime, it->second.back().utime) > us(cfg_.max_feature_age_s) ? candidates_.erase(it) : std::next(it);
  if (!good) {
    candidates_.erase(m.track_id);
    return;
  }
  std::vector<features_t>& c = candidates_[m.track_id];
  c.push_back(m);
  if (c.size() > static_cast<std::size_t>(std::max(1, cfg_.acquire_samples))) c.erase(c.begin());
  // The pair is in when every instance it shows has come (the tracker names how many).
  int in_pair = 0;
  for (const auto& [id, v] : candidates_) in_pair += !v.empty() && v.back().utime == m.utime;
  if (in_pair < m.num_tracks) return;
  // Of those seen well enough, the one nearest the taught part acquire_lead_s from now: a part coming into
  // the view rather than one leaving it. One already acquire_past_m past the taught part along its own
  // motion is let pass: it would leave the view while the arm sets off after it.
  const Vec3 p_taught = cfg_.taught.X_RW_look().translation();
  int best = 0;
  double best_d = INFINITY;
  for (const auto& [id, v] : candidates_) {
    if (static_cast<int>(v.size()) < cfg_.acquire_samples || v.back().utime != m.utime) continue;
    const auto p = [&](const features_t& f) { return Vec3(part_in_base(f).translation()); };
    Vec3 ahead = p(v.back());
    if (v.size() >= 2 && v.back().utime > v.front().utime) {
      const Vec3 velocity = (p(v.back()) - p(v.front())) / duration_s(v.back().utime - v.front().utime);
      if (velocity.norm() > kMovingMps && (p(v.back()) - p_taught).dot(velocity.normalized()) > cfg_.acquire_past_m) continue;
      ahead += velocity * cfg_.acquire_lead_s;
    }
    if ((ahead - p_taught).norm() < best_d) best_d = (ahead - p_taught).norm(), best = id;
  }
  if (best == 0) return;
  const std::vector<features_t> chosen = std::move(candidates_[best]);
  candidates_.clear();
  track_ = best;
  for (const features_t& f : chosen) measure(f, f.utime == m.utime ? t0 : Clock::now());
}

void PlannerNode::measure(const features_t& m, Clock::time_point t0) {
  const double t = seconds(m.utime);
  if (m.track_id != 0) track_ = m.track_id, track_utime_ = m.utime;
  const Transform X_RC1 = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FC1;
  PlanarMotion off;
  const Transform X_RW = on_rest_plane(X_RC1 * msgs::from_lcm(m.X_C1W, "X_C1W"), &off);
  if (off.tilt_rad > cfg_.off_plane_rad || std::abs(off.height_m) > cfg_.off_plane_m) {
    ++off_plane_;
    char what[160];
    std::snprintf(what, sizeof what, "features seq %lld: the part %.1f mm off its taught height, tilted %.1f deg: not lying flat on the plane, refused",
                  static_cast<long long>(m.seq), off.height_m * 1e3, off.tilt_rad * 180 / M_PI);
    health_.event("part_off_plane", what);
    good_in_row_ = 0;
    return;
  }
  // The tracker's covariance is of the right perturbation X_C1W * exp(xi): the same xi perturbs X_RW.
  const Mat6 cov = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.cov_X_C1W);
  const bool has_cov = cov.diagonal().minCoeff() > 0;
  UpdateResult r = pose_.update(t, X_RW, has_cov ? &cov : nullptr);
  // The same measurement on the belt: the part moved back by the belt's travel at its exposure. A new
  // belt epoch (the encoder's count restarted) starts the belt's predictor again.
  if (cfg_.use_encoder)
    if (const std::optional<double> s = belt_.travel(t)) {
      if (pose_on_belt_epoch_ != belt_.epoch()) {
        pose_on_belt_.reset();
        pose_on_belt_epoch_ = belt_.epoch();
      }
      const Transform X_BW = Eigen::Translation3d(-*s * belt_.direction()) * X_RW;
      const UpdateResult rb = pose_on_belt_.update(t, X_BW, has_cov ? &cov : nullptr);
      if (using_belt_) r = rb;  // gated as the predictor in use judges it
    }
  if (r != UpdateResult::Accepted && r != UpdateResult::Dropped) {
    good_in_row_ = 0;
    return;
  }
  const std::optional<Transform> X_RW_filtered = filtered_X_RW(t);
  for (const feature_t& f : m.features) {
    auto it = points_.find(f.id);
    if (it == points_.end() || !f.seen_c1 || !f.seen_c2 || !(f.p_C1[2] > 0)) continue;
    const Vec3 p_R = X_RC1 * Vec3(f.p_C1[0], f.p_C1[1], f.p_C1[2]);
    const Mat3 c_C1 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(f.cov_C1);
    const Mat3 c_R = X_RC1.linear() * c_C1 * X_RC1.linear().transpose();
    it->second.update(t, p_R, c_C1.trace() > 0 ? &c_R : nullptr);
    if (X_RW_filtered) point_X_RW_[f.id] = *X_RW_filtered;
    meas_p_R_[f.id] = p_R;
  }
  ++good_in_row_;
  have_meas_ = true;
  meas_t_ = t;
  meas_utime_ = m.utime;
  meas_X_RW_ = X_RW;
  meas_seq_ = m.seq;
  meas_compute_ms_ = m.processing_ms + ms_since(t0);
  meas_latency_open_ = true;
}

Transform PlannerNode::on_rest_plane(const Transform& X_RW, PlanarMotion* off) const {
  if (!cfg_.rest_normal_R) return X_RW;
  const Transform X_RW_look = cfg_.taught.X_RW_look();
  const PlanarMotion p = planar_motion(X_RW * X_RW_look.inverse(), *cfg_.rest_normal_R, cfg_.taught.X_RGa.translation());
  if (off) *off = p;
  return p.D_R * X_RW_look;
}

bool PlannerNode::measurement_fresh(std::int64_t utime) const {
  return have_meas_ && since_us(utime, meas_utime_) <= us(cfg_.max_feature_age_s);
}

void PlannerNode::forget_part() {
  pose_.reset();
  pose_on_belt_.reset();
  pose_on_belt_epoch_ = 0;
  using_belt_ = false;
  for (auto& [id, f] : points_) f.reset();
  point_X_RW_.clear();
  meas_p_R_.clear();
  have_meas_ = false;
  good_in_row_ = 0;
  track_ = 0;
  candidates_.clear();
}

std::optional<Transform> PlannerNode::on_belt_X_BW(double t) const {
  const double t0 = pose_on_belt_.last_time();
  return pose_on_belt_.predict(std::clamp(t, t0, t0 + cfg_.max_residual_extrapolation_s));
}

std::optional<Transform> PlannerNode::filtered_X_RW(double t) const {
  if (using_belt_) {
    const double tb = std::max(t, pose_on_belt_.last_time());
    const std::optional<Transform> X_BW = on_belt_X_BW(tb);
    const std::optional<double> s = belt_.travel(tb);
    if (X_BW && s) return Eigen::Translation3d(*s * belt_.direction()) * *X_BW;
  }
  return pose_.predict(std::max(t, pose_.last_time()));
}

std::optional<Transform> PlannerNode::predicted_X_RW(double t) const {
  if (!have_meas_) return std::nullopt;
  if (!cfg_.predict) return meas_X_RW_;
  return filtered_X_RW(t);
}

std::vector<Vec3> PlannerNode::predicted_path(double t, double dt, int n) const {
  std::vector<Vec3> out;
  if (!have_meas_ || !cfg_.predict) return out;
  // The belt's travel is known only 0.1 s past its newest sample: further on, at its speed over the last
  // half second (the encoder's last 20 ms, quantised, would put a second ahead millimetres off).
  const double t0 = std::max(t, pose_on_belt_.last_time());
  const std::optional<double> s0 = using_belt_ ? belt_.travel(t0) : std::nullopt;
  double v = belt_.speed();
  if (const std::optional<Vec3> d = s0 ? belt_.displacement(t0 - 0.5, t0) : std::nullopt) v = d->dot(belt_.direction()) / 0.5;
  for (int k = 1; k <= n; ++k) {
    const double tk = t + k * dt;
    std::optional<Transform> X;
    if (s0) {
      if (const std::optional<Transform> X_BW = on_belt_X_BW(tk))
        X = Eigen::Translation3d((*s0 + v * (std::max(tk, t0) - t0)) * belt_.direction()) * *X_BW;
    } else {
      X = pose_.predict(std::max(tk, pose_.last_time()));
    }
    if (!X) break;
    out.push_back(X->translation());
  }
  return out;
}

}  // namespace vgrip::nodes
