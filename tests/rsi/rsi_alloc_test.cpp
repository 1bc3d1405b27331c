// What the datagram-to-answer path allocates, counted by replacing the global operator new in this test
// binary (counting only while a cycle runs): nothing while the arm holds, runs a PTP, or tracks a moving
// target with a fresh command every cycle (the cycle that takes a PTP or LIN makes its profile or path).
#include <catch2/catch.hpp>

// A sanitizer brings its own allocator and pairs every new with its delete: no replacement there (and
// the counts mean something only in a plain build).
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)

#include <cstdlib>
#include <new>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/rsi/rsi_driver.hpp"

namespace {
thread_local bool g_counting = false;
thread_local long g_allocations = 0;
}  // namespace

// Every form of new and delete, so that whatever this binary allocates is malloc'd and freed alike.
void* operator new(std::size_t n) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting) ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace vgrip;
using namespace vgrip::rsi;

namespace {
constexpr double kDeg = M_PI / 180.0;

/// Allocations per datagram over n cycles of a controller whose axes follow the answers.
long allocations(RsiDriver& drv, Joints& q, std::uint64_t& ipoc, int n, const std::function<void()>& before = {}) {
  long total = 0;
  for (int k = 0; k < n; ++k) {
    if (before) before();
    RobotDatagram d;
    d.ipoc = ipoc;
    for (int i = 0; i < 6; ++i) d.ai_pos[static_cast<std::size_t>(i)] = q[i] / kDeg;
    char in[1024], out[512];
    const std::size_t len = write_robot(d, in, sizeof in);
    g_allocations = 0;
    g_counting = true;
    const std::size_t m = drv.on_datagram(std::string_view(in, len), out, sizeof out);
    g_counting = false;
    total += g_allocations;
    REQUIRE(m > 0);
    SensorAnswer a;
    REQUIRE(parse_answer(std::string_view(out, m), a) == ParseError::None);
    for (int i = 0; i < 6; ++i) q[i] = drv.q_start()[i] + a.ak[static_cast<std::size_t>(i)] * kDeg;
    ipoc += 4;
  }
  return total;
}
}  // namespace

TEST_CASE("driver: no allocation from datagram to answer while holding, in a PTP, or tracking a moving target", "[rsi]") {
  const ArmModel model;
  const Transform X_FG(Eigen::Translation3d(0, 0, 0.2));
  RsiDriver drv(model, X_FG, RsiDriverConfig{});
  Joints q = (Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg;
  std::uint64_t ipoc = 1000;
  allocations(drv, q, ipoc, 1);  // the session starts
  CHECK(allocations(drv, q, ipoc, 100) == 0);  // holding
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.joint_target = true;
  ptp.q = q + Joints::Constant(3 * kDeg);
  drv.submit(ptp);
  allocations(drv, q, ipoc, 1);  // the cycle that takes the command (the profile is made there)
  CHECK(allocations(drv, q, ipoc, 100) == 0);  // running the PTP
  // TRACK, a fresh command every cycle as the planner sends them, after a target moving at 0.25 m/s.
  ArmCommand track;
  track.mode = ArmMode::Track;
  track.X_RG = model.forward(q) * X_FG;
  track.target_twist << 0.25, 0, 0, 0, 0, 0.1;
  track.lin = LinLimits{1.5, 6.0, 2.5, 10.0};
  const Joints q_before = q;
  const long total = allocations(drv, q, ipoc, 100, [&] {
    track.X_RG.translation().x() += 0.25 * 0.004;
    drv.submit(track);
  });
  CHECK(total == 0);
  CHECK(drv.last().mode == ArmMode::Track);
  CHECK((q - q_before).cwiseAbs().maxCoeff() > 0.5 * kDeg);  // the arm did follow
}

#endif  // no sanitizer
