#include "vgrip/nodes/tracker_node.hpp"

#include <chrono>
#include <cmath>
#include <tuple>
#include <future>
#include <spdlog/spdlog.h>
#include <stdexcept>
#include <string>

#include "vgrip/geometry/se3.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"

namespace vgrip::nodes {

TrackerNode::TrackerNode(lcm::LCM& lcm, const TrackerNodeConfig& cfg)
    : lcm_(lcm),
      cfg_(cfg),
      det1_(cfg.detector),
      det2_(cfg.detector),
      estimator_(cfg.rig, cfg.part, cfg.pose),
      monitor_(cfg.epipolar) {
  for (const TagPlacement& t : cfg.part.tags)
    if (t.family != cfg.detector.family)
      throw std::invalid_argument(std::string("tracker: the part's tag ") + std::to_string(t.id) + " is " + to_string(t.family) +
                                  ", the detector looks for " + to_string(cfg.detector.family));
  runtime::InboxConfig ic;
  ic.max_age_us = cfg.max_image_age_us;
  if (cfg.model_tracking) model_ = std::make_unique<ModelTracker>(cfg.rig, cfg.part.size, cfg.model);
  images_ = std::make_unique<runtime::Inbox<stereo_image_t>>(lcm, cfg.auth, cfg.channels.stereo(), health_, clock_,
                                                    [this](const stereo_image_t& m) { on_images(m); }, ic);
}

TrackerNode::~TrackerNode() = default;

void TrackerNode::idle(std::int64_t steady_us) {
  if (cfg_.images_timeout_us <= 0 || last_image_steady_us_ == INT64_MIN || silence_said_) return;
  if (steady_us - last_image_steady_us_ < cfg_.images_timeout_us) return;
  // Stamped just after the last images: nothing newer was seen, and the next real pair is not older.
  features_t f{};
  f.utime = last_image_utime_ + 1;
  f.seq = seq_++;
  f.images_seq = last_image_seq_;
  f.num_features = 0;
  f.has_pose = false;
  msgs::to_lcm(Transform::Identity(), f.X_C1W);
  std::copy_n(last_X_RF_, 16, f.X_RF);
  f.status = features_t::STATUS_LOST;
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.features(), f);
  ++silence_lost_;
  silence_said_ = true;
  past_.clear();  // the next pose starts a new track: no prediction across the silence
  if (model_) model_->stop();
  spdlog::warn("tracker: no stereo pair for {} ms: STATUS_LOST published", (steady_us - last_image_steady_us_) / 1000);
}

void TrackerNode::on_images(const stereo_image_t& m) {
  const auto t0 = std::chrono::steady_clock::now();
  if (m.c1.width != cfg_.rig.c1.width || m.c1.height != cfg_.rig.c1.height || m.c2.width != cfg_.rig.c2.width ||
      m.c2.height != cfg_.rig.c2.height)
    return health_.reject(msgs::Reject::Invalid, cfg_.channels.stereo(), "image size does not match the calibration");
  last_image_steady_us_ = runtime::steady_now_us();
  last_image_utime_ = m.utime;
  last_image_seq_ = m.seq;
  std::copy_n(m.X_RF, 16, last_X_RF_);
  silence_said_ = false;
  const GrayImage i1 = msgs::from_lcm(m.c1), i2 = msgs::from_lcm(m.c2);
  const Transform X_RC1 = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.X_FC1;
  const std::optional<Transform> predicted = predicted_X_C1W(m.utime, X_RC1);
  // The two images are independent until matching: camera 2's tags are found on a second thread.
  const auto detect = [&](const std::optional<PixelRect>& r1, const std::optional<PixelRect>& r2) {
    const auto one = [](TagDetector& d, const GrayImage& i, const std::optional<PixelRect>& r) { return r ? d.detect(i, *r) : d.detect(i); };
    std::vector<TagDetection> d2;
    std::future<void> second;
    if (cfg_.parallel_cameras) second = std::async(std::launch::async, [&] { d2 = one(det2_, i2, r2); });
    std::vector<TagDetection> d1 = one(det1_, i1, r1);
    if (cfg_.parallel_cameras)
      second.get();
    else
      d2 = one(det2_, i2, r2);
    return std::make_pair(std::move(d1), std::move(d2));
  };
  // Where the tags will be: around the predicted pose, grown by the motion since the last measured one.
  std::optional<PixelRect> roi1, roi2;
  if (cfg_.roi.enabled && predicted) {
    const Transform X_C1W_last = X_RC1.inverse() * past_.back().X_RW;
    const Transform X_C2C1 = cfg_.rig.X_C1C2.inverse();
    // On the whole image's grid of the detector's threshold tiles (4 decimated pixels): a tag inside the
    // region is found with the same corners as in the whole image.
    const int align = 4 * static_cast<int>(std::ceil(cfg_.detector.quad_decimate));
    roi1 = predicted_tag_roi(cfg_.rig.c1, cfg_.part, *predicted, X_C1W_last, cfg_.roi, align);
    roi2 = predicted_tag_roi(cfg_.rig.c2, cfg_.part, X_C2C1 * *predicted, X_C2C1 * X_C1W_last, cfg_.roi, align);
  }
  const bool in_regions = roi1 && roi2;
  auto [d1, d2] = in_regions ? detect(roi1, roi2) : detect(std::nullopt, std::nullopt);
  TagPoseResult r = estimator_.estimate(d1, d2, &monitor_, predicted);
  bool reacquired = false;
  if (in_regions) {
    ++roi_frames_;
    if (!r.has_pose) {  // not where it was predicted: the whole images, now
      ++roi_misses_;
      std::tie(d1, d2) = detect(std::nullopt, std::nullopt);
      r = estimator_.estimate(d1, d2, &monitor_, predicted);
      reacquired = r.has_pose;  // the tags, away from their prediction (not the edges, which follow it)
    }
  }
  bool from_model = false;
  double model_quality = 0;
  if (r.has_pose) {
    last_tag_cov_ = r.covariance;
  } else if (model_ && predicted) {
    from_model = pose_from_edges(i1, i2, *predicted, r, &model_quality);
  }
  if (r.has_pose) {
    past_.push_back({m.utime, X_RC1 * r.X_C1W});
    // Found away from its prediction: the step from the last pose is no velocity to predict with.
    if (past_.size() > 2 || reacquired) past_.erase(past_.begin(), past_.end() - 1 - (reacquired ? 0 : 1));
  }
  if (!from_model && model_ && model_->tracking()) model_->stop();  // the tags are back (or the part is gone)
  features_t f = features_message(m, r, from_model, model_quality);
  f.processing_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.features(), f);
  if (last_health_utime_ == INT64_MIN || m.utime - last_health_utime_ >= 1000000) {
    msgs::publish(lcm_, cfg_.auth, cfg_.channels.health(), health_.to_lcm(m.utime, health_seq_++));
    last_health_utime_ = m.utime;
  }
}

std::optional<Transform> TrackerNode::predicted_X_C1W(std::int64_t utime, const Transform& X_RC1) const {
  if (past_.size() != 2 || utime - past_[1].utime > cfg_.model_max_gap_us || past_[1].utime <= past_[0].utime) return std::nullopt;
  const double s = static_cast<double>(utime - past_[0].utime) / static_cast<double>(past_[1].utime - past_[0].utime);
  return X_RC1.inverse() * interpolate_screw(past_[0].X_RW, past_[1].X_RW, s);
}

bool TrackerNode::pose_from_edges(const GrayImage& i1, const GrayImage& i2, const Transform& X_C1W_pred, TagPoseResult& r,
                                  double* quality) {
  if (!model_->tracking()) model_->init(i1, i2, X_C1W_pred);
  const std::optional<ModelTrack> t = model_->track(i1, i2, X_C1W_pred);
  if (!t) return false;
  // Only a part wholly in both views: at the image's edge the edges pin the pose down too weakly.
  for (const Vec3& p_W : cfg_.part.corners()) {
    const Vec3 p1 = t->X_C1W * p_W, p2 = cfg_.rig.X_C1C2.inverse() * p1;
    const auto u1 = cfg_.rig.c1.project(p1), u2 = cfg_.rig.c2.project(p2);
    if (!(u1 && u2 && cfg_.rig.c1.in_image(*u1, 2) && cfg_.rig.c2.in_image(*u2, 2))) return false;
  }
  r.has_pose = true;
  r.X_C1W = t->X_C1W;
  // ViSP's own covariance under-reports: the last tag pose's, four times wider.
  r.covariance = 4.0 * last_tag_cov_;
  *quality = cfg_.model_quality * std::clamp(1.0 - t->projection_error_deg / cfg_.model.max_projection_error_deg, 0.0, 1.0);
  ++model_poses_;
  return true;
}

features_t TrackerNode::features_message(const stereo_image_t& m, const TagPoseResult& r, bool from_model, double model_quality) {
  features_t f{};
  f.utime = m.utime;  // the exposure, not now
  f.seq = seq_++;
  f.images_seq = m.seq;
  for (const TagFeature& t : r.features) {
    feature_t x{};
    x.id = t.id;
    x.seen_c1 = t.seen_c1;
    x.seen_c2 = t.seen_c2;
    x.px_c1[0] = t.px_c1.x(), x.px_c1[1] = t.px_c1.y();
    x.px_c2[0] = t.px_c2.x(), x.px_c2[1] = t.px_c2.y();
    if (t.triangulated) {
      for (int i = 0; i < 3; ++i) x.p_C1[i] = t.p_C1[i];
      for (int i = 0; i < 9; ++i) x.cov_C1[i] = t.cov_C1(i / 3, i % 3);
    }
    x.epipolar_err_px = std::isfinite(t.epipolar_err_px) ? t.epipolar_err_px : -1;
    f.features.push_back(x);
  }
  f.num_features = static_cast<int32_t>(f.features.size());
  f.has_pose = r.has_pose;
  msgs::to_lcm(r.has_pose ? r.X_C1W : Transform::Identity(), f.X_C1W);
  std::copy_n(m.X_RF, 16, f.X_RF);  // where the cameras were: the planner needs it to put the part in R
  for (int i = 0; i < 36; ++i) f.cov_X_C1W[i] = r.covariance(i / 6, i % 6);
  f.quality = from_model ? model_quality : r.has_pose ? std::clamp(1.0 - r.rms_px / cfg_.pose.max_rms_px, 0.0, 1.0) : 0.0;
  f.status = r.has_pose ? features_t::STATUS_OK : r.features.empty() ? features_t::STATUS_NO_OBJECT : features_t::STATUS_LOST;
  return f;
}

}  // namespace vgrip::nodes
