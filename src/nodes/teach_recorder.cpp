#include "vgrip/nodes/teach_recorder.hpp"

#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"

namespace vgrip::nodes {

TeachRecorder::TeachRecorder(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& ch, const Transform& X_FC1,
                             const Transform& X_FG, int frames)
    : frames_(std::max(1, frames)) {
  cell_.X_FC1 = X_FC1;
  cell_.X_FG = X_FG;
  features_in_ = std::make_unique<runtime::Inbox<features_t>>(lcm, auth, ch.features(), health_, clock_,
                                                     [this](const features_t& m) { on_features(m); });
  status_in_ = std::make_unique<runtime::Inbox<arm_status_t>>(lcm, auth, ch.arm_status(), health_, clock_, [this](const arm_status_t& m) {
    for (int i = 0; i < 6; ++i) q_[i] = m.q[i];
    X_RF_ = msgs::from_lcm(m.X_RF, "X_RF");
    have_status_ = true;
  });
}

TeachRecorder::~TeachRecorder() = default;

void TeachRecorder::mark_look() {
  if (!have_status_) {
    error_ = "no arm status yet";
    return;
  }
  cell_.q_look = q_;
  cell_.X_RF_look = X_RF_;
  have_look_ = true;
  collecting_ = true;
  look_frames_ = 0;
  t_sum_.setZero();
  q_sum_.setZero();
  points_.clear();
}

void TeachRecorder::on_features(const features_t& m) {
  if (!collecting_ || look_frames_ >= frames_ || !m.has_pose || m.status != features_t::STATUS_OK) return;
  const Transform X = msgs::from_lcm(m.X_C1W, "X_C1W");
  t_sum_ += X.translation();
  Eigen::Quaterniond q(X.linear());
  if (q_sum_.dot(q.coeffs()) < 0) q.coeffs() *= -1;  // one hemisphere, so the mean is meaningful
  q_sum_ += q.coeffs();
  for (const feature_t& f : m.features)
    if (f.seen_c1 && f.seen_c2 && f.p_C1[2] > 0) {
      auto& p = points_.try_emplace(f.id, Vec3::Zero(), 0).first->second;  // Eigen vectors start uninitialised
      p.first += Vec3(f.p_C1[0], f.p_C1[1], f.p_C1[2]);
      ++p.second;
    }
  if (++look_frames_ == frames_) {
    cell_.X_C1W = make_transform(Eigen::Quaterniond(q_sum_.normalized()).toRotationMatrix(), t_sum_ / frames_);
    cell_.point_ids.clear();
    cell_.p_C1.clear();
    for (const auto& [id, p] : points_)  // only points seen in every frame: the same set each time
      if (p.second == frames_) cell_.point_ids.push_back(id), cell_.p_C1.push_back(p.first / p.second);
    collecting_ = false;
  }
}

std::optional<Transform> TeachRecorder::tcp_now() const {
  if (!have_status_) {
    error_ = "no arm status yet";
    return std::nullopt;
  }
  return X_RF_ * cell_.X_FG;
}

void TeachRecorder::mark_gb() {
  if (const auto X = tcp_now()) mark_gb(*X);
}

void TeachRecorder::mark_ga() {
  if (const auto X = tcp_now()) mark_ga(*X);
}

void TeachRecorder::mark_gb(const Transform& X_RGb) {
  cell_.X_RGb = X_RGb;
  have_gb_ = true;
}

void TeachRecorder::mark_ga(const Transform& X_RGa) {
  cell_.X_RGa = X_RGa;
  have_ga_ = true;
}

std::optional<TaughtCell> TeachRecorder::cell() const {
  if (!have_look_) return error_ = "Look not recorded", std::nullopt;
  if (!look_done()) return error_ = "the tracker measured the part at Look in " + std::to_string(look_frames_) + " of " +
                                    std::to_string(frames_) + " frames",
                    std::nullopt;
  if (!have_gb_) return error_ = "Gb not recorded", std::nullopt;
  if (!have_ga_) return error_ = "Ga not recorded", std::nullopt;
  return cell_;
}

}  // namespace vgrip::nodes
