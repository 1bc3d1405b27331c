// The chapter's genetic algorithm (section 4.1): corrections of both hand-eye frames coded as binary
// chains, scored by eq. (19), the stereo repeatability of fixed points seen from several stations.
#include "vgrip/calib/refine.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <random>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/stereo/triangulator.hpp"

namespace vgrip {

namespace {

constexpr double kUntriangulatedM = 1.0;  // m: worse than any deviation a rig near its calibration gives

// Eq. (19) for given hand-eye frames, over the stations of the views.
class RepeatabilityCriterion {
 public:
  explicit RepeatabilityCriterion(const StereoViews& v) : c1_(v.c1), c2_(v.c2) {
    for (std::size_t k = 0; k < v.X_RF.size() && k < v.pixels.size(); ++k) {
      std::vector<std::pair<Vec2, Vec2>> xn;
      for (const auto& [p1, p2] : v.pixels[k]) {
        const auto a = c1_.undistort(p1);
        const auto b = c2_.undistort(p2);
        if (!a || !b) break;
        xn.emplace_back(*a, *b);
      }
      if (xn.size() != v.pixels[k].size() || (!xn_.empty() && xn.size() != xn_[0].size())) continue;
      X_RF_.push_back(v.X_RF[k]);
      xn_.push_back(std::move(xn));
    }
  }
  std::size_t stations() const { return xn_.size(); }

  /// Eq. (19): the sum of |deviation| of every coordinate from the first station; `worst` the largest one.
  /// A point the candidate rig cannot triangulate counts kUntriangulatedM in each coordinate.
  double operator()(const Transform& X_FC1, const Transform& X_FC2, double* worst = nullptr) const {
    StereoRig rig{c1_, c2_, X_FC1.inverse() * X_FC2};
    const StereoTriangulator tri(rig);
    TriangulationOptions o;
    o.method = TriangulationMethod::Linear;  // eq. (14), as the chapter measured
    const std::size_t n = xn_[0].size();
    std::vector<std::optional<Vec3>> first(n);
    double f = 0;
    for (std::size_t k = 0; k < xn_.size(); ++k) {
      const Transform X_RC1 = X_RF_[k] * X_FC1;
      for (std::size_t i = 0; i < n; ++i) {
        const Triangulation t = tri.from_normalized(xn_[k][i].first, xn_[k][i].second, o);
        const bool measured = t.ok() && (k == 0 || first[i]);
        if (!measured) {  // a rig that cannot triangulate the point (parallel rays, behind a camera) is a bad rig
          if (k > 0) f += 3 * kUntriangulatedM;
          if (worst && k > 0) *worst = std::max(*worst, kUntriangulatedM);
          continue;
        }
        const Vec3 P = X_RC1 * t.p_C1;
        if (k == 0) {
          first[i] = P;
        } else {
          f += (*first[i] - P).cwiseAbs().sum();
          if (worst) *worst = std::max(*worst, (*first[i] - P).cwiseAbs().maxCoeff());
        }
      }
    }
    return f;
  }

 private:
  PinholeCamera c1_, c2_;
  std::vector<Transform> X_RF_;
  std::vector<std::vector<std::pair<Vec2, Vec2>>> xn_;
};

struct FrameParams {
  double v[6];  // x, y, z (mm), A, B, C (deg)
};

FrameParams frame_params(const Transform& X) {
  const KukaFrame f = kuka_from_transform(X);
  return {{f.x_mm, f.y_mm, f.z_mm, f.a_deg, f.b_deg, f.c_deg}};
}

Transform corrected(const FrameParams& p, const double* delta) {
  return transform_from_kuka({p.v[0] + delta[0], p.v[1] + delta[1], p.v[2] + delta[2], p.v[3] + delta[3],
                              p.v[4] + delta[4], p.v[5] + delta[5]});
}

int bits_for(double range, double precision) {
  int b = 1;
  while (std::ldexp(1.0, b) < range / precision) ++b;  // least a with (k2 - k1) 10^n <= 2^a
  return b;
}

using Chromosome = std::vector<char>;

// Eq. (20): the corrections as binary chains, translations of C1 (3 x a bits), angles of C1 (3 x b), then
// the same for C2; a chain's value maps linearly onto [-range, +range).
struct GaCoding {
  explicit GaCoding(const GaOptions& opt)
      : a(bits_for(2 * opt.range_mm, opt.precision)), b(bits_for(2 * opt.range_deg, opt.precision)), len(6 * a + 6 * b),
        range_mm(opt.range_mm), range_deg(opt.range_deg) {}
  void decode(const Chromosome& c, double* delta) const {
    int pos = 0;
    for (int cam = 0; cam < 2; ++cam)
      for (int j = 0; j < 6; ++j) {
        const int nb = j < 3 ? a : b;
        const double range = j < 3 ? range_mm : range_deg;
        double dec = 0;
        for (int k = 0; k < nb; ++k) dec = 2 * dec + c[pos++];
        delta[6 * cam + j] = -range + dec * 2 * range / std::ldexp(1.0, nb);
      }
  }
  /// (Nearly) zero correction: the leading 1 of each chain is the midpoint.
  Chromosome zero() const {
    Chromosome c(len);
    for (int pos = 0, cam = 0; cam < 2; ++cam)
      for (int j = 0; j < 6; ++j) {
        const int nb = j < 3 ? a : b;
        for (int k = 0; k < nb; ++k) c[pos++] = static_cast<char>(k == 0);
      }
    return c;
  }
  int a, b, len;
  double range_mm, range_deg;
};

// One generation: the elite pass unchanged, the rest by roulette selection on the fitness C - f (C the
// generation's worst f: Michalewicz's windowing keeps it >= 0), one-point crossover and bit mutation.
void next_generation(std::vector<Chromosome>& pop, std::vector<double>& f, const GaOptions& opt,
                     const std::function<double(const Chromosome&)>& eval, std::mt19937& rng,
                     std::uniform_real_distribution<double>& u01) {
  const int len = static_cast<int>(pop[0].size());
  std::vector<int> order(opt.population);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) { return f[x] < f[y]; });
  const double C = f[order.back()] + 1e-12;
  std::vector<double> cum(opt.population);
  double acc = 0;
  for (int i = 0; i < opt.population; ++i) cum[i] = (acc += C - f[i]);
  auto select = [&]() -> const Chromosome& {
    const double r = u01(rng) * acc;
    return pop[std::lower_bound(cum.begin(), cum.end(), r) - cum.begin()];
  };
  std::vector<Chromosome> next;
  std::vector<double> nf;
  for (int e = 0; e < opt.elite; ++e) {
    next.push_back(pop[order[e]]);
    nf.push_back(f[order[e]]);
  }
  while (static_cast<int>(next.size()) < opt.population) {
    Chromosome x = select(), y = select();
    if (u01(rng) < opt.p_crossover) {
      const int cut = 1 + static_cast<int>(rng() % (len - 1));
      std::swap_ranges(x.begin() + cut, x.end(), y.begin() + cut);
    }
    for (Chromosome* c : {&x, &y}) {
      for (char& bit : *c)
        if (u01(rng) < opt.p_mutation) bit ^= 1;
      if (static_cast<int>(next.size()) < opt.population) {
        nf.push_back(eval(*c));
        next.push_back(*c);
      }
    }
  }
  pop.swap(next);
  f.swap(nf);
}

}  // namespace

StereoViews stereo_views(const CalibDataset& d) {
  StereoViews v;
  if (!d.cameras.count("C1") || !d.cameras.count("C2")) return v;
  v.c1 = d.cameras.at("C1");
  v.c2 = d.cameras.at("C2");
  for (const CalibStation& s : d.stations) {
    if (!s.pixels.count("C1") || !s.pixels.count("C2") || s.pixels.at("C1").size() != s.pixels.at("C2").size()) continue;
    std::vector<std::pair<Vec2, Vec2>> px;
    for (std::size_t i = 0; i < s.pixels.at("C1").size(); ++i) px.emplace_back(s.pixels.at("C1")[i], s.pixels.at("C2")[i]);
    v.X_RF.push_back(s.X_RF);
    v.pixels.push_back(std::move(px));
  }
  return v;
}

GaResult refine_ga(const CalibDataset& d, const RigCalibration& init, const GaOptions& opt) {
  GaResult out = refine_ga(stereo_views(d), init, opt);
  if (out.ok()) out.calib.X_target = estimate_target(d, out.calib);
  return out;
}

GaResult refine_ga(const StereoViews& views, const RigCalibration& init, const GaOptions& opt) {
  GaResult out;
  out.calib = init;
  out.calib.method = init.method + "+ga";
  if (init.eye_to_hand || !init.X_hand.count("C1") || !init.X_hand.count("C2")) {
    out.status = CalibStatus::InvalidOptions;
    out.message = "the GA of section 4.1 refines the two hand-eye frames of an eye-in-hand stereo rig";
    return out;
  }
  if (opt.population < opt.elite + 2 || opt.generations < 1) {
    out.status = CalibStatus::InvalidOptions;
    out.message = "GA: population must exceed elite + 1 and generations be >= 1";
    return out;
  }
  const RepeatabilityCriterion crit(views);
  if (crit.stations() < 2) {
    out.status = CalibStatus::InsufficientData;
    out.message = "GA needs at least 2 stations seen by both cameras";
    return out;
  }
  const FrameParams f1 = frame_params(init.X_hand.at("C1")), f2 = frame_params(init.X_hand.at("C2"));
  const GaCoding code(opt);
  out.bits = code.len;
  const auto eval = [&](const Chromosome& c) {
    double delta[12];
    code.decode(c, delta);
    return crit(corrected(f1, delta), corrected(f2, delta + 6));
  };
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Chromosome> pop(opt.population, Chromosome(code.len));
  for (Chromosome& c : pop)
    for (char& bit : c) bit = static_cast<char>(rng() & 1u);
  // One chromosome starts at (nearly) zero correction, so the result can never be worse than the frames it
  // was given. (The chapter starts fully random.)
  pop[0] = code.zero();
  const double zero[12] = {};
  out.f_initial_m = crit(corrected(f1, zero), corrected(f2, zero + 6));
  std::vector<double> f(opt.population);
  for (int i = 0; i < opt.population; ++i) f[i] = eval(pop[i]);
  for (int g = 0; g < opt.generations; ++g) {
    next_generation(pop, f, opt, eval, rng, u01);
    if (opt.progress) opt.progress(g + 1, *std::min_element(f.begin(), f.end()));
  }
  const int best = static_cast<int>(std::min_element(f.begin(), f.end()) - f.begin());
  code.decode(pop[best], out.corrections);
  out.f_final_m = f[best];
  out.calib.X_hand["C1"] = corrected(f1, out.corrections);
  out.calib.X_hand["C2"] = corrected(f2, out.corrections + 6);
  out.status = CalibStatus::Ok;
  return out;
}

double views_worst_repeat_m(const StereoViews& views, const RigCalibration& c) {
  const RepeatabilityCriterion crit(views);
  double worst = 0;
  if (crit.stations() > 0) crit(c.X_hand.at("C1"), c.X_hand.at("C2"), &worst);
  return worst;
}

}  // namespace vgrip
