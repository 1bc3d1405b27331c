#include "vgrip/vision/tag_pose.hpp"

#include <map>
#include <optional>

#include "vgrip/pose/absolute_orientation.hpp"

namespace vgrip {

namespace {

// A first pose: 3D-3D on the triangulated corners, or PnP in the camera that sees most, where a planar
// tag seen head on by one camera has its two poses told apart by the prior. None: out.message says why.
std::optional<Transform> first_pose(const StereoRig& rig, const TagPoseConfig& cfg, const std::vector<Vec3>& p_C1,
                                    const std::vector<Vec3>& p_W, const PoseView& v1, const PoseView& v2,
                                    const std::optional<Transform>& prior, TagPoseResult& out) {
  const PoseFit ao = absolute_orientation(p_C1, p_W);
  if (ao.ok()) return ao.X;
  const bool use1 = v1.p_W.size() >= v2.p_W.size();
  const PoseView& v = use1 ? v1 : v2;
  if (v.p_W.size() < 4) {
    out.message = "fewer than one whole tag seen";
    return std::nullopt;
  }
  const PnpResult r = solve_pnp(*v.camera, v.p_W, v.px);
  if (!r.fit.ok()) {
    out.message = "PnP: " + r.fit.message;
    return std::nullopt;
  }
  Transform X0 = use1 ? r.fit.X : rig.X_C1C2 * r.fit.X;
  out.mono = v1.p_W.empty() || v2.p_W.empty();
  if (prior && out.mono) {
    // The two poses fit almost equally: take the one near the prior unless it fits clearly worse (1.5x the
    // RMS of PnP's, plus the assumed corner noise).
    const Transform X_CW_prior = use1 ? *prior : rig.X_C1C2.inverse() * *prior;
    const PnpResult q = refine_pnp(*v.camera, v.p_W, v.px, X_CW_prior, cfg.pixel_sigma);
    if (q.fit.ok() && q.fit.rms <= 1.5 * r.fit.rms + cfg.pixel_sigma) X0 = use1 ? q.fit.X : rig.X_C1C2 * q.fit.X;
  }
  return X0;
}

}  // namespace

TagPoseEstimator::TagPoseEstimator(const StereoRig& rig, const BoxPartModel& model, const TagPoseConfig& cfg)
    : rig_(rig), tri_(rig), model_(model), cfg_(cfg) {}

namespace {
// One camera as a rig whose second camera never sees anything: the triangulator wants a baseline, which
// no estimate of one camera uses.
StereoRig mono_rig(const PinholeCamera& camera) {
  StereoRig r;
  r.c1 = r.c2 = camera;
  r.X_C1C2 = make_transform(Mat3::Identity(), Vec3(1, 0, 0));
  return r;
}
}  // namespace

TagPoseEstimator::TagPoseEstimator(const PinholeCamera& camera, const BoxPartModel& model, const TagPoseConfig& cfg)
    : TagPoseEstimator(mono_rig(camera), model, cfg) {
  mono_ = true;
}

TagPoseResult TagPoseEstimator::estimate(const std::vector<TagDetection>& c1, const std::vector<TagDetection>& c2,
                                         EpipolarMonitor* monitor, const std::optional<Transform>& prior) const {
  if (mono_ && !c2.empty()) throw std::invalid_argument("a one-camera tag pose estimator given camera 2's detections");
  TagPoseResult out;
  std::map<int, const TagPlacement*> tags;
  for (const TagPlacement& t : model_.tags) tags[t.id] = &t;
  std::map<int, TagFeature> feats;  // by feature id
  std::map<int, Vec3> model_point;
  auto add = [&](const std::vector<TagDetection>& dets, bool first) {
    for (const TagDetection& d : dets) {
      const auto it = tags.find(d.id);
      if (it == tags.end()) continue;  // not on this part: not ours
      const auto cw = it->second->corners_W();
      for (int k = 0; k < 4; ++k) {
        TagFeature& f = feats[d.id * 4 + k];
        f.id = d.id * 4 + k;
        model_point[f.id] = cw[static_cast<std::size_t>(k)];
        (first ? f.seen_c1 : f.seen_c2) = true;
        (first ? f.px_c1 : f.px_c2) = d.corners[static_cast<std::size_t>(k)];
      }
    }
  };
  add(c1, true);
  add(c2, false);
  if (feats.empty()) {
    out.message = "no tag of the part in view";
    return out;
  }
  std::vector<Vec3> p_C1, p_W;
  PoseView v1{&rig_.c1, Transform::Identity(), {}, {}}, v2{&rig_.c2, rig_.X_C1C2.inverse(), {}, {}};
  for (auto& [id, f] : feats) {
    if (f.seen_c1) v1.p_W.push_back(model_point[id]), v1.px.push_back(f.px_c1);
    if (f.seen_c2) v2.p_W.push_back(model_point[id]), v2.px.push_back(f.px_c2);
    if (!f.seen_c1 || !f.seen_c2) continue;
    const auto u1 = undistorted_pixel(rig_.c1, f.px_c1), u2 = undistorted_pixel(rig_.c2, f.px_c2);
    f.epipolar_err_px = u1 && u2 ? sampson_distance(tri_.F(), *u1, *u2) : INFINITY;
    if (monitor) monitor->add(f.epipolar_err_px);
    if (!(f.epipolar_err_px <= cfg_.epipolar_gate_px)) {
      ++out.epipolar_rejects;
      continue;
    }
    const Triangulation t = tri_.from_pixels(f.px_c1, f.px_c2);
    if (!t.ok()) continue;
    f.triangulated = true;
    f.p_C1 = t.p_C1;
    f.cov_C1 = triangulation_covariance(rig_, t.p_C1, cfg_.pixel_sigma);
    p_C1.push_back(t.p_C1);
    p_W.push_back(model_point[id]);
  }
  const std::optional<Transform> X0 = first_pose(rig_, cfg_, p_C1, p_W, v1, v2, prior, out);
  if (!X0) return out;
  std::vector<PoseView> views;
  if (!v1.p_W.empty()) views.push_back(v1);
  if (!v2.p_W.empty()) views.push_back(v2);
  const PnpResult r = refine_multiview(views, *X0, cfg_.pixel_sigma);
  out.features.reserve(feats.size());
  for (auto& [id, f] : feats) out.features.push_back(f);
  if (!r.fit.ok() || !(r.fit.rms <= cfg_.max_rms_px)) {
    out.message = "pose fit rejected (reprojection RMS " + std::to_string(r.fit.rms) + " px)";
    return out;
  }
  out.has_pose = true;
  out.X_C1W = r.fit.X;
  out.covariance = r.covariance;
  out.rms_px = r.fit.rms;
  return out;
}

}  // namespace vgrip
