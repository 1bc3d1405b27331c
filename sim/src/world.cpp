#include "vgrip/sim/world.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyFixedConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vgrip::sim {

namespace {

btVector3 bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 eig(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }

btTransform bt(const Transform& X) {
  const Mat3& R = X.linear();
  btMatrix3x3 m(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  return btTransform(m, bt(Vec3(X.translation())));
}

Transform eig(const btTransform& T) {
  Transform X = Transform::Identity();
  const btMatrix3x3& m = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = m[r][c];
  X.translation() = eig(T.getOrigin());
  return X;
}

// The belt's state, reachable from the contact callback through the belt's user pointer.
struct BeltState {
  btVector3 direction;
  double speed = 0;
};

constexpr int kBeltTag = 0x7e17;

// A static belt that moves what lies on it: each contact's first friction direction is the belt's
// direction and its target relative speed the belt speed (Bullet's "contact motion").
bool belt_contact(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int, const btCollisionObjectWrapper* w1,
                  int, int) {
  const btCollisionObject* o0 = w0->getCollisionObject();
  const btCollisionObject* o1 = w1->getCollisionObject();
  const btCollisionObject* belt = o0->getUserIndex() == kBeltTag ? o0 : o1->getUserIndex() == kBeltTag ? o1 : nullptr;
  if (!belt) return false;
  const auto* st = static_cast<const BeltState*>(belt->getUserPointer());
  cp.m_lateralFrictionDir1 = st->direction;
  cp.m_lateralFrictionDir2 = cp.m_normalWorldOnB.cross(st->direction).normalized();
  cp.m_contactMotion1 = static_cast<btScalar>(belt == o1 ? st->speed : -st->speed);
  cp.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
  return true;
}

}  // namespace

struct World::Impl {
  WorldConfig cfg;
  ArmModel model;
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> statics;
  std::unique_ptr<btMultiBody> arm;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> motors;
  std::vector<std::unique_ptr<btDefaultMotionState>> motion_states;
  std::vector<Transform> retired_pose;  // a retired part's last pose (its body is gone)
  std::vector<std::unique_ptr<btRigidBody>> parts;
  std::vector<PartSpec> part_specs;
  std::unique_ptr<btMultiBodyFixedConstraint> grasp;
  std::unique_ptr<btCollisionObject> gripper_body;  ///< for contact tests only, not in the world
  btCollisionObject* belt_object = nullptr;
  btCollisionObject* floor_object = nullptr;
  int held = -1;
  int released = -1;  ///< the part the jaws let go of last (their touch while they open is the release)
  enum class Jaws { Open, Closing, Closed, Opening } jaws = Jaws::Open;
  int clear_between = -1;  // the part between the fingers, clear of both, at the end of the last step
  double opening = 0;  // m, set to the maximum in the constructor
  BeltState belt;
  double belt_travel = 0;  // m, the belt's surface since the start
  btTransform link6_to_flange;
  double t = 0;

  explicit Impl(const WorldConfig& c) : cfg(c), model(c.geometry, c.limits) {
    world = std::make_unique<btMultiBodyDynamicsWorld>(&dispatcher, &broadphase, &solver, &collision_config);
    world->setGravity(btVector3(0, 0, -9.81));
    world->getSolverInfo().m_solverMode |= SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;
    world->getSolverInfo().m_numIterations = 10;
    gContactAddedCallback = belt_contact;
    add_ground();
    if (cfg.with_belt) add_belt();
    build_arm();
    opening = cfg.jaw_max_opening;
    build_gripper_body();
  }

  ~Impl() {
    if (grasp) world->removeMultiBodyConstraint(grasp.get());
    for (auto& m : motors) world->removeMultiBodyConstraint(m.get());
    for (auto& p : parts)
      if (p) world->removeRigidBody(p.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (arm) world->removeMultiBody(arm.get());
    for (auto& s : statics) world->removeCollisionObject(s.get());
  }

  btCollisionShape* keep(btCollisionShape* s) {
    shapes.emplace_back(s);
    return s;
  }

  void add_ground() {
    auto* o = new btCollisionObject();
    o->setCollisionShape(keep(new btStaticPlaneShape(btVector3(0, 0, 1), 0)));
    o->setFriction(0.8);
    world->addCollisionObject(o);
    statics.emplace_back(o);
    floor_object = o;
  }

  // The gripper body in the flange frame (z towards the TCP): a palm box and two fingers (children 1 and 2,
  // moved with the opening by place_fingers).
  void build_gripper_body() {
    if (!(cfg.jaw_max_opening > 0) || !(cfg.jaw_speed > 0)) throw std::invalid_argument("gripper: jaw opening and speed must be positive");
    auto* body = static_cast<btCompoundShape*>(keep(new btCompoundShape()));
    const double tcp = cfg.X_FG.translation().z();
    const double palm_bottom = tcp - 0.06, finger_tip = tcp + 0.02;
    auto* palm = keep(new btBoxShape(btVector3(0.06, 0.06, 0.5 * palm_bottom)));
    body->addChildShape(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, 0.5 * palm_bottom)), palm);
    auto* finger = keep(new btBoxShape(btVector3(0.01, 0.03, 0.5 * (finger_tip - palm_bottom))));
    for (int k = 0; k < 2; ++k) body->addChildShape(btTransform::getIdentity(), finger);
    gripper_body = std::make_unique<btCollisionObject>();
    gripper_body->setCollisionShape(body);
    place_fingers();
  }

  void place_fingers() {
    auto* body = static_cast<btCompoundShape*>(gripper_body->getCollisionShape());
    const double tcp = cfg.X_FG.translation().z(), z = 0.5 * ((tcp - 0.06) + (tcp + 0.02)), x = 0.5 * opening + 0.01;
    body->updateChildTransform(1, btTransform(btQuaternion::getIdentity(), btVector3(-x, 0, z)), false);
    body->updateChildTransform(2, btTransform(btQuaternion::getIdentity(), btVector3(x, 0, z)), true);
  }

  // The part whose centre lies between the fingers (near the TCP across the jaws and along the tool
  // axis) and the opening at which a finger meets it; {-1, 0} when none.
  std::pair<int, double> part_between() const {
    const Transform X_RG = flange() * cfg.X_FG;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i]) continue;  // retired
      const Transform X_GW = X_RG.inverse() * eig(parts[i]->getWorldTransform());
      const Vec3 p = X_GW.translation();
      // Jaws close along the gripper's x axis: the part's half extent along it.
      const Vec3 ext = X_GW.linear().cwiseAbs() * (0.5 * part_specs[i].size);
      if (std::abs(p.y()) < 0.03 && std::abs(p.z()) < 0.03 && std::abs(p.x()) < 0.5 * cfg.jaw_max_opening)
        return {static_cast<int>(i), 2 * (std::abs(p.x()) + ext.x())};
    }
    return {-1, 0.0};
  }

  void attach(std::size_t i) {
    btRigidBody* body = parts[i].get();
    if (part_specs[i].fixtured) {  // the fixture lets go: a free body from now on
      world->removeRigidBody(body);
      btVector3 inertia;
      body->getCollisionShape()->calculateLocalInertia(part_specs[i].mass, inertia);
      body->setMassProps(part_specs[i].mass, inertia);
      body->setCollisionFlags(body->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT);
      body->updateInertiaTensor();
      body->setActivationState(DISABLE_DEACTIVATION);
      world->addRigidBody(body);
      part_specs[i].fixtured = false;
    }
    const btTransform link6 = arm->getLink(5).m_cachedWorldTransform;
    const btTransform rel = link6.inverse() * body->getWorldTransform();
    grasp = std::make_unique<btMultiBodyFixedConstraint>(arm.get(), 5, body, rel.getOrigin(), btVector3(0, 0, 0), rel.getBasis(),
                                                         btMatrix3x3::getIdentity());
    grasp->setMaxAppliedImpulse(1e4);
    world->addMultiBodyConstraint(grasp.get());
    held = static_cast<int>(i);
  }

  // One step of the jaws: closing until a finger touches a part that fits (held) or the jaws shut; opening
  // to the full opening.
  void step_jaws() {
    const double d = cfg.jaw_speed * cfg.dt;
    const auto [i, width] = part_between();
    if (jaws == Jaws::Closing) {
      const double before = opening;
      opening = std::max(0.0, opening - d);
      if (i >= 0 && width >= opening) {
        // Met during this step: held, where it was touched. A part that was clear between the fingers a
        // step ago is met, even if it moved towards a finger meanwhile (a part carried across the jaw axis
        // grows wider between them faster than the step closes them). One that came between them already
        // wider than they were (the gripper came down on a part that does not fit): they stop on it,
        // holding nothing.
        if (i == clear_between || width <= before) {
          opening = std::clamp(width, opening, before);
          attach(static_cast<std::size_t>(i));
        } else {
          opening = before;
        }
        jaws = Jaws::Closed;
      } else if (opening == 0) {
        jaws = Jaws::Closed;
      }
    } else if (jaws == Jaws::Opening) {
      opening = std::min(cfg.jaw_max_opening, opening + d);
      if (opening == cfg.jaw_max_opening) jaws = Jaws::Open;
    }
    clear_between = i >= 0 && width < opening ? i : -1;
  }

  void add_belt() {
    const Vec3 d = cfg.belt.direction.normalized();
    belt.direction = bt(d);
    belt.speed = cfg.belt.speed;
    const double thick = 0.05;
    auto* o = new btCollisionObject();
    o->setCollisionShape(keep(new btBoxShape(btVector3(0.5 * cfg.belt.length, 0.5 * cfg.belt.width, 0.5 * thick))));
    Transform X = Transform::Identity();
    X.linear() = Eigen::AngleAxisd(std::atan2(d.y(), d.x()), Vec3::UnitZ()).toRotationMatrix();
    X.translation() = cfg.belt.centre - Vec3(0, 0, 0.5 * thick);
    o->setWorldTransform(bt(X));
    o->setFriction(0.8);
    o->setUserIndex(kBeltTag);
    o->setUserPointer(&belt);
    o->setCollisionFlags(o->getCollisionFlags() | btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
    world->addCollisionObject(o);
    statics.emplace_back(o);
    belt_object = o;
  }

  // The arm as a btMultiBody with every link frame aligned with the base at q = 0, so that pivots and
  // centres of mass are plain offsets of the kinematic model's geometry.
  void build_arm() {
    const ArmGeometry& g = cfg.geometry;
    const Vec3 pivot[6] = {Vec3(0, 0, 0),
                           Vec3(g.a1, 0, g.d1),
                           Vec3(g.a1 + g.a2, 0, g.d1),
                           Vec3(g.a1 + g.a2, 0, g.d1 + g.a3),
                           Vec3(g.a1 + g.a2 + g.d4, 0, g.d1 + g.a3),
                           Vec3(g.a1 + g.a2 + g.d4, 0, g.d1 + g.a3)};
    const Vec3 axis[6] = {-Vec3::UnitZ(), Vec3::UnitY(), Vec3::UnitY(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitX()};
    const Vec3 com[6] = {Vec3(0.5 * g.a1, 0, 0.5 * g.d1), pivot[1] + Vec3(0.5 * g.a2, 0, 0), pivot[2] + Vec3(0.1, 0, 0.5 * g.a3),
                         pivot[3] + Vec3(0.5 * g.d4, 0, 0), pivot[4] + Vec3(0.04, 0, 0), pivot[4] + Vec3(0.5 * g.d6, 0, 0)};
    const Vec3 half[6] = {Vec3(0.3, 0.3, 0.5 * g.d1), Vec3(0.5 * g.a2, 0.12, 0.12), Vec3(0.2, 0.12, 0.15),
                          Vec3(0.5 * g.d4, 0.08, 0.08), Vec3(0.06, 0.06, 0.06), Vec3(0.5 * g.d6, 0.05, 0.05)};
    const double mass[6] = {250, 150, 90, 40, 15, 5};
    arm = std::make_unique<btMultiBody>(6, 0.0, btVector3(0, 0, 0), true, false);
    arm->setBaseWorldTransform(btTransform::getIdentity());
    for (int i = 0; i < 6; ++i) {
      btBoxShape* box = static_cast<btBoxShape*>(keep(new btBoxShape(bt(half[i]))));
      btVector3 inertia;
      box->calculateLocalInertia(mass[i], inertia);
      const Vec3 parent_com = i == 0 ? Vec3::Zero() : com[i - 1];
      arm->setupRevolute(i, mass[i], inertia, i - 1, btQuaternion::getIdentity(), bt(axis[i]), bt(Vec3(pivot[i] - parent_com)),
                         bt(Vec3(com[i] - pivot[i])), true);
    }
    arm->finalizeMultiDof();
    arm->setHasSelfCollision(false);
    arm->setLinearDamping(0);
    arm->setAngularDamping(0);
    arm->setMaxCoordinateVelocity(100);
    world->addMultiBody(arm.get());
    for (int i = 0; i < 6; ++i) {
      auto* col = new btMultiBodyLinkCollider(arm.get(), i);
      col->setCollisionShape(shapes[shapes.size() - 6 + i].get());
      world->addCollisionObject(col, btBroadphaseProxy::DefaultFilter, 0);  // motors need colliders; nothing to hit
      arm->getLink(i).m_collider = col;
      colliders.emplace_back(col);
    }
    // Flange in link 6's frame (at its centre of mass): the model's flange at q = 0.
    Transform F0 = Transform::Identity();
    F0.linear() = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix();
    F0.translation() = pivot[5] + Vec3(g.d6, 0, 0) - com[5];
    link6_to_flange = bt(F0);
    for (int i = 0; i < 6; ++i) {
      auto* m = new btMultiBodyJointMotor(arm.get(), i, 0, 0, cfg.max_joint_torque * cfg.dt);
      m->setErp(0.5);
      world->addMultiBodyConstraint(m);
      motors.emplace_back(m);
    }
    reset(cfg.q_initial);
  }

  void reset(const Joints& q) {
    for (int i = 0; i < 6; ++i) {
      arm->setJointPos(i, q[i]);
      arm->setJointVel(i, 0);
    }
    btAlignedObjectArray<btQuaternion> sq;
    btAlignedObjectArray<btVector3> sm;
    arm->forwardKinematics(sq, sm);
    btAlignedObjectArray<btQuaternion> wq;
    btAlignedObjectArray<btVector3> wl;
    arm->updateCollisionObjectWorldTransforms(wq, wl);
    set_targets(q, Joints::Zero());
  }

  void set_targets(const Joints& q, const Joints& qd) {
    for (int i = 0; i < 6; ++i) {
      const double qc = std::clamp(q[i], cfg.limits.lower[i], cfg.limits.upper[i]);
      const double vc = std::clamp(qd[i], -cfg.limits.max_velocity[i], cfg.limits.max_velocity[i]);
      motors[i]->setPositionTarget(qc, 1.0);
      motors[i]->setVelocityTarget(vc, 1.0);
    }
  }

  Transform flange() const { return eig(arm->getLink(5).m_cachedWorldTransform * link6_to_flange); }
};

World::World(const WorldConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
World::~World() = default;

void World::step() {
  impl_->step_jaws();
  impl_->world->stepSimulation(impl_->cfg.dt, 0, impl_->cfg.dt);
  btAlignedObjectArray<btQuaternion> wq;
  btAlignedObjectArray<btVector3> wl;
  impl_->arm->updateCollisionObjectWorldTransforms(wq, wl);
  impl_->t += impl_->cfg.dt;
  impl_->belt_travel += impl_->belt.speed * impl_->cfg.dt;
}

double World::time() const { return impl_->t; }
const WorldConfig& World::config() const { return impl_->cfg; }

Joints World::joint_positions() const {
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = impl_->arm->getJointPos(i);
  return q;
}

Joints World::joint_velocities() const {
  Joints v;
  for (int i = 0; i < 6; ++i) v[i] = impl_->arm->getJointVel(i);
  return v;
}

Transform World::X_RF() const { return impl_->flange(); }
void World::set_joint_targets(const Joints& q, const Joints& qd) { impl_->set_targets(q, qd); }
void World::reset_joints(const Joints& q) { impl_->reset(q); }

int World::add_part(const PartSpec& spec, const Transform& X_RW) {
  if (!(spec.size.minCoeff() > 0) || !(spec.mass > 0)) throw std::invalid_argument("part: size and mass must be positive");
  btBoxShape* box = static_cast<btBoxShape*>(impl_->keep(new btBoxShape(bt(Vec3(0.5 * spec.size)))));
  btVector3 inertia;
  box->calculateLocalInertia(spec.mass, inertia);
  auto* ms = new btDefaultMotionState(bt(X_RW));
  impl_->motion_states.emplace_back(ms);
  // A fixtured part starts as a static body (mass 0): exactly still until the gripper takes it.
  btRigidBody::btRigidBodyConstructionInfo info(spec.fixtured ? 0.0 : spec.mass, ms, box, spec.fixtured ? btVector3(0, 0, 0) : inertia);
  info.m_friction = spec.friction;
  auto* body = new btRigidBody(info);
  body->setActivationState(DISABLE_DEACTIVATION);
  impl_->world->addRigidBody(body);
  impl_->parts.emplace_back(body);
  impl_->part_specs.push_back(spec);
  impl_->retired_pose.emplace_back(Transform::Identity());
  return static_cast<int>(impl_->parts.size()) - 1;
}

int World::part_count() const { return static_cast<int>(impl_->parts.size()); }

void World::retire_part(int id) {
  if (id < 0 || id >= part_count()) throw std::invalid_argument("retire_part: no part " + std::to_string(id));
  if (id == impl_->held) throw std::invalid_argument("retire_part: part " + std::to_string(id) + " is held");
  auto& body = impl_->parts[static_cast<std::size_t>(id)];
  if (!body) return;
  impl_->retired_pose[static_cast<std::size_t>(id)] = eig(body->getWorldTransform());
  impl_->world->removeRigidBody(body.get());
  body.reset();
}

bool World::part_retired(int id) const { return !impl_->parts.at(static_cast<std::size_t>(id)); }

Transform World::part_pose(int id) const {
  const auto& body = impl_->parts.at(static_cast<std::size_t>(id));
  return body ? eig(body->getWorldTransform()) : impl_->retired_pose[static_cast<std::size_t>(id)];
}

Vec3 World::part_velocity(int id) const {
  const auto& body = impl_->parts.at(static_cast<std::size_t>(id));
  return body ? eig(body->getLinearVelocity()) : Vec3::Zero();
}

void World::set_belt_speed(double mps) {
  if (!std::isfinite(mps)) throw std::invalid_argument("belt speed is not finite");
  if (mps == impl_->belt.speed) return;
  impl_->belt.speed = mps;
  // Contacts already made keep the speed they were made with (the callback runs when a point is added):
  // a part at rest on a stopped belt would never move again. Give them the new speed.
  btDispatcher* d = impl_->world->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    if (m->getBody0() != impl_->belt_object && m->getBody1() != impl_->belt_object) continue;
    const btScalar v = static_cast<btScalar>(m->getBody1() == impl_->belt_object ? mps : -mps);
    for (int k = 0; k < m->getNumContacts(); ++k) m->getContactPoint(k).m_contactMotion1 = v;
  }
}

double World::belt_speed() const { return impl_->belt.speed; }
double World::belt_travel() const { return impl_->belt_travel; }

int World::nearest_part(const Vec3& p_R) const {
  int best = -1;
  double d_best = INFINITY;
  for (int i = 0; i < part_count(); ++i)
    if (const double d = (part_pose(i).translation() - p_R).norm(); !part_retired(i) && d < d_best) d_best = d, best = i;
  return best;
}

void World::close_gripper() {
  if (impl_->jaws == Impl::Jaws::Open || impl_->jaws == Impl::Jaws::Opening) impl_->jaws = Impl::Jaws::Closing;
}

void World::open_gripper() {
  if (impl_->grasp) impl_->world->removeMultiBodyConstraint(impl_->grasp.get());
  impl_->grasp.reset();
  impl_->released = impl_->held;
  impl_->held = -1;
  if (impl_->jaws == Impl::Jaws::Closed || impl_->jaws == Impl::Jaws::Closing) impl_->jaws = Impl::Jaws::Opening;
}

double World::jaw_opening() const { return impl_->opening; }
bool World::jaws_closed() const { return impl_->jaws == Impl::Jaws::Closed; }
bool World::jaws_open() const { return impl_->jaws == Impl::Jaws::Open; }
int World::held_part() const { return impl_->held; }

namespace {
constexpr double kReleaseGrazeM = 0.0005;
struct DeepestContact : btCollisionWorld::ContactResultCallback {
  double depth = 0;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int, const btCollisionObjectWrapper*, int,
                           int) override {
    depth = std::max(depth, static_cast<double>(-cp.getDistance()));
    return 0;
  }
};
}  // namespace

std::vector<GripperContact> World::gripper_contacts() const {
  Impl& m = *impl_;
  m.place_fingers();
  m.gripper_body->setWorldTransform(bt(X_RF()));
  std::vector<GripperContact> out;
  const auto test = [&](btCollisionObject* o, const std::string& name, double allowed_m) {
    DeepestContact cb;
    m.world->contactPairTest(m.gripper_body.get(), o, cb);
    if (cb.depth > allowed_m) out.push_back({name, cb.depth});
  };
  if (m.belt_object) test(m.belt_object, "belt", 0);
  if (m.floor_object) test(m.floor_object, "floor", 0);
  // The part just let go of, while the jaws open off it: a graze is the fingers leaving it (a lossy run
  // counted one 0.0001 mm sample so); pushing into it still counts.
  for (std::size_t i = 0; i < m.parts.size(); ++i)
    if (m.parts[i] && static_cast<int>(i) != m.held)
      test(m.parts[i].get(), "part" + std::to_string(i),
           static_cast<int>(i) == m.released && m.jaws == Impl::Jaws::Opening ? kReleaseGrazeM : 0.0);
  return out;
}

}  // namespace vgrip::sim
