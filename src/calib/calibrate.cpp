#include "vgrip/calib/calibrate.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace vgrip {

CalibDataset without_station(const CalibDataset& d, std::size_t k) {
  CalibDataset out = d;
  out.stations.erase(out.stations.begin() + static_cast<std::ptrdiff_t>(k));
  return out;
}

HeldOutEvidence held_out_evidence(const CalibDataset& d, const RigCalibration& full,
                                  const std::function<std::optional<RigCalibration>(const CalibDataset&)>& calibrate) {
  HeldOutEvidence e;
  double ss = 0;
  std::size_t n = 0;
  const std::size_t corners = static_cast<std::size_t>(d.target.cols * d.target.rows);
  for (std::size_t k = 0; k < d.stations.size(); ++k) {
    const std::optional<RigCalibration> c = calibrate(without_station(d, k));
    if (!c) continue;
    const CalibDataset one{d.target, d.cameras, {d.stations[k]}};  // the held-out station alone
    bool predicted = false;
    for (const auto& [cam, px] : d.stations[k].pixels) {
      if (!c->X_hand.count(cam)) continue;
      ss += std::pow(reprojection_rms(one, *c, cam), 2) * static_cast<double>(corners);
      n += corners;
      predicted = true;
    }
    e.stations += predicted;
  }
  e.loso_rms_px = n ? std::sqrt(ss / static_cast<double>(n)) : std::numeric_limits<double>::infinity();
  double mm = 0, deg = 0;
  for (const auto& [cam, X] : full.X_hand) {
    const TargetScatter s = target_scatter(d, full, cam);
    mm += s.rms_mm * s.rms_mm;
    deg += s.rms_deg * s.rms_deg;
  }
  const double cams = static_cast<double>(std::max<std::size_t>(1, full.X_hand.size()));
  e.scatter_mm = std::sqrt(mm / cams);
  e.scatter_deg = std::sqrt(deg / cams);
  return e;
}

namespace {

double mean_reprojection(const CalibDataset& d, const RigCalibration& c) {
  double rms = 0;
  for (const auto& [cam, X] : c.X_hand) rms += reprojection_rms(d, c, cam);
  return rms / static_cast<double>(std::max<std::size_t>(1, c.X_hand.size()));
}

// The refinement of `from` on d as the options ask; nullopt where it fails.
// `keep`, when given, gets the refinement's result and, on failure, `why` its reason.
std::optional<RigCalibration> refined(const CalibDataset& d, const RigCalibration& from, const RigOptions& o,
                                      RigResult* keep = nullptr, std::string* why = nullptr) {
  if (o.refine == Refinement::Lsq) {
    LsqResult r = refine_lsq(d, from, o.lsq);
    if (why && !r.ok()) *why = "least-squares refinement: " + r.message;
    if (!r.ok()) return std::nullopt;
    if (keep) keep->lsq = r;
    return r.calib;
  }
  GaOptions ga = o.ga;
  if (!keep) ga.progress = nullptr;  // the held-out runs are counted by the check's own progress
  GaResult r = refine_ga(d, from, ga);
  if (why && !r.ok()) *why = "GA: " + r.message;
  if (!r.ok()) return std::nullopt;
  if (keep) keep->ga = r;
  return r.calib;
}

// "held-out reprojection R px (closed form C), target scatter ... (...), N stations held out"
std::string evidence_line(const HeldOutEvidence& r, const HeldOutEvidence& c) {
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "held-out reprojection %.3f px (closed form %.3f), target scatter %.3f mm %.4f deg (%.3f mm %.4f deg), %d "
                "stations held out",
                r.loso_rms_px, c.loso_rms_px, r.scatter_mm, r.scatter_deg, c.scatter_mm, c.scatter_deg, r.stations);
  return buf;
}

}  // namespace

RigResult calibrate_rig(const CalibDataset& d, const RigOptions& o) {
  RigResult out;
  if (const std::string problem = check_dataset(d); !problem.empty()) {
    out.status = CalibStatus::InsufficientData;
    out.message = problem;
    return out;
  }
  double best = std::numeric_limits<double>::infinity();
  for (HandEyeMethod m : o.methods) {
    ClosedFormRig r = calibrate_closed_form(d, m, o.eye_to_hand, o.poses);
    if (!r.ok()) {
      out.status = r.status;
      out.message = std::string(to_string(m)) + ": " + r.message;
      return out;
    }
    const double rms = mean_reprojection(d, r.calib);
    out.reprojection_px[m] = rms;
    if (rms < best) best = rms, out.best_method = m;
    out.closed_forms.emplace(m, std::move(r));
  }
  if (out.closed_forms.empty()) {
    out.status = CalibStatus::InvalidOptions;
    out.message = "no closed-form method asked for";
    return out;
  }
  const RigCalibration& closed = out.closed_forms.at(out.best_method).calib;
  out.calib = closed;
  out.status = CalibStatus::Ok;
  if (o.refine == Refinement::None) {
    out.verdict = std::string("closed form ") + to_string(out.best_method) + ", not refined";
    return out;
  }
  std::string refine_failure;
  const std::optional<RigCalibration> ref = refined(d, closed, o, &out, &refine_failure);
  if (!ref) {
    out.status = CalibStatus::SolverFailed;
    out.message = refine_failure;
    return out;
  }
  out.calib = *ref;
  out.refinement_kept = true;
  out.verdict = "refined (" + ref->method + "), not checked";
  if (!o.check) return out;

  // The same pipeline without each station in turn: the method the full data chose, then its refinement,
  // with the noises the full data gave (one station more or less hardly moves them; estimating them again
  // in every fold made the check 4 times slower: 6.2 s against 1.5 s on a 15-station stereo set).
  const HandEyeMethod m = out.best_method;
  RigOptions fold = o;
  if (out.lsq && out.lsq->pixel_sigma > 0) {
    fold.lsq.pixel_sigma = out.lsq->pixel_sigma;
    fold.lsq.robot_sigma_mm = out.lsq->robot_sigma_mm;
    fold.lsq.robot_sigma_deg = out.lsq->robot_sigma_deg;
  }
  const auto without = [&](bool refine, const char* what) {
    return [&fold, &d, m, refine, what, done = std::size_t{0}](const CalibDataset& dk) mutable -> std::optional<RigCalibration> {
      if (fold.progress)
        fold.progress("check: " + std::string(what) + ", station " + std::to_string(++done) + "/" + std::to_string(d.stations.size()) +
                      " held out");
      const ClosedFormRig r = calibrate_closed_form(dk, m, fold.eye_to_hand, fold.poses);
      if (!r.ok()) return std::nullopt;
      return refine ? refined(dk, r.calib, fold) : std::optional<RigCalibration>(r.calib);
    };
  };
  out.closed_evidence = held_out_evidence(d, closed, without(false, "closed form"));
  out.refined_evidence = held_out_evidence(d, *ref, without(true, "refined"));
  const HeldOutEvidence& c = *out.closed_evidence;
  const HeldOutEvidence& r = *out.refined_evidence;
  const bool loso_worse = r.loso_rms_px > o.worse_loso * c.loso_rms_px;
  const bool scatter_worse = r.scatter_mm > o.worse_scatter * c.scatter_mm || r.scatter_deg > o.worse_scatter * c.scatter_deg;
  const std::string worse = loso_worse && scatter_worse ? "held-out reprojection and target scatter are"
                            : loso_worse                ? "held-out reprojection is"
                                                        : "target scatter is";
  if (!loso_worse && !scatter_worse) {
    out.verdict = "refined (" + ref->method + "): " + evidence_line(r, c);
  } else {
    out.refinement_kept = false;
    out.calib = closed;
    out.verdict = "kept the closed form " + closed.method + ": the refinement's " + worse + " worse: " + evidence_line(r, c);
  }
  return out;
}

}  // namespace vgrip
