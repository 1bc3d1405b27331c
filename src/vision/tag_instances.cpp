#include "vgrip/vision/tag_instances.hpp"

#include <algorithm>
#include <map>
#include <optional>

#include "vgrip/pose/pnp.hpp"

namespace vgrip {

namespace {

struct Hypothesis {
  const TagDetection* d;
  bool camera1;
  bool ok = false;
  Vec3 tag_C1 = Vec3::Zero();     // the tag's centre by its own PnP: well determined, its turn aside
  Vec3 centre_C1 = Vec3::Zero();  // the part's centre by it: off by the tag's turn times its offset
};

struct Group {
  TagInstance inst;
  std::vector<const Hypothesis*> members;
  Vec3 sum = Vec3::Zero();
  void add(const Hypothesis& h) {
    (h.camera1 ? inst.c1 : inst.c2).push_back(*h.d);
    members.push_back(&h);
    sum += h.centre_C1;
    inst.centre_C1 = sum / static_cast<double>(members.size());
  }
  std::size_t size() const { return members.size(); }
};

}  // namespace

std::vector<TagInstance> group_tag_instances(const StereoRig& rig, const BoxPartModel& part, const std::vector<TagDetection>& c1,
                                             const std::vector<TagDetection>& c2, const TagInstanceConfig& cfg) {
  std::map<int, const TagPlacement*> tags;
  for (const TagPlacement& t : part.tags) tags[t.id] = &t;
  std::vector<Hypothesis> hs;
  hs.reserve(c1.size() + c2.size());
  PnpOptions opt;
  // SqPnP's seed alone is 1-3 px off on one tag's four corners; refined, the tag's centre is within a few mm.
  opt.seed = PnpSeed::Ippe;
  opt.refine = true;
  const auto add = [&](const std::vector<TagDetection>& dets, bool camera1) {
    for (const TagDetection& d : dets) {
      const auto it = tags.find(d.id);
      if (it == tags.end()) continue;
      const auto cw = it->second->corners_W();
      const PnpResult r = solve_pnp(camera1 ? rig.c1 : rig.c2, {cw.begin(), cw.end()}, {d.corners.begin(), d.corners.end()}, opt);
      Hypothesis h{&d, camera1};
      if (r.fit.ok()) {
        const Transform X_C1W = camera1 ? r.fit.X : rig.X_C1C2 * r.fit.X;
        h.ok = true;
        h.tag_C1 = X_C1W * it->second->X_WT.translation();
        h.centre_C1 = X_C1W.translation();
      }
      hs.push_back(h);
    }
  };
  add(c1, true);
  add(c2, false);
  // The surest first: camera 1's, by the detector's decoding margin, then camera 2's.
  std::stable_sort(hs.begin(), hs.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return a.camera1 != b.camera1 ? a.camera1 : a.d->decision_margin > b.d->decision_margin;
  });
  // One part's tags lie as far apart as the model has them (a tag seen by both cameras: at one place);
  // a tag joins the group it fits with every member of, the best fitting such group.
  const auto misfit = [&](const Hypothesis& h, const Group& g) -> double {
    double worst = 0;
    for (const Hypothesis* m : g.members) {
      if (m->d->id == h.d->id && m->camera1 == h.camera1) return INFINITY;  // one tag is seen once by a camera
      const double model = (tags.at(m->d->id)->X_WT.translation() - tags.at(h.d->id)->X_WT.translation()).norm();
      worst = std::max(worst, std::abs((m->tag_C1 - h.tag_C1).norm() - model));
    }
    return worst;
  };
  std::vector<Group> groups;
  std::vector<const Hypothesis*> homeless;
  for (const Hypothesis& h : hs) {
    if (!h.ok) {
      homeless.push_back(&h);
      continue;
    }
    Group* best = nullptr;
    double best_misfit = cfg.tolerance_m;
    bool doubled = false;  // the same tag twice at one place is no second part
    for (Group& g : groups) {
      const double e = misfit(h, g);
      if (e < best_misfit) best = &g, best_misfit = e;
      for (const Hypothesis* m : g.members) doubled = doubled || (m->d->id == h.d->id && m->camera1 == h.camera1 && (m->tag_C1 - h.tag_C1).norm() < cfg.tolerance_m);
    }
    if (!best && doubled) continue;
    if (!best) {
      groups.emplace_back();
      best = &groups.back();
    }
    best->add(h);
  }
  if (groups.empty() && !homeless.empty()) groups.emplace_back();
  if (groups.size() == 1)
    for (const Hypothesis* h : homeless) {
      auto& v = h->camera1 ? groups.front().inst.c1 : groups.front().inst.c2;
      if (std::none_of(v.begin(), v.end(), [&](const TagDetection& d) { return d.id == h->d->id; })) v.push_back(*h->d);
    }
  std::stable_sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.size() > b.size(); });
  std::vector<TagInstance> out;
  out.reserve(groups.size());
  for (Group& g : groups) out.push_back(std::move(g.inst));
  return out;
}

}  // namespace vgrip
