// SafetyStateMachine::update() allocates nothing: neither Eigen (EIGEN_RUNTIME_NO_MALLOC guard)
// nor anything else (this executable replaces the global operator new with a counting one).
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "safety_harness.hpp"

namespace {
bool g_counting = false;
long g_allocations = 0;

void* counted_alloc(std::size_t n) {
  if (g_counting) {
    ++g_allocations;
  }
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace cdpr {
namespace {

using test::SafetyHarness;

// Runs one update with every allocation forbidden (Eigen) or counted (everything else).
SafetyUpdateStatus guarded_step(SafetyHarness& h, long& allocations) {
  ++h.in.cycle;
  h.in.stamp_ns += h.period_ns;
  h.refresh_topics();
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  const SafetyUpdateStatus s = h.machine.update(h.in, h.out);
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  allocations += g_allocations;
  h.in.requests = {};
  return s;
}

TEST(SafetyAllocation, CountingAllocatorSeesAllocations) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new std::string(100, 'x');  // the counter works (a failing test if it does not)
  g_counting = false;
  delete p;
  EXPECT_GE(g_allocations, 1);
}

TEST(SafetyAllocation, UpdateIsAllocationFreeThroughEveryCause) {
  for (const char* name : {"romp", "rowc"}) {
    SCOPED_TRACE(name);
    SafetyHarness h(name);
    h.start();
    long allocations = 0;
    int updates = 0;
    auto run = [&](int n) {
      for (int k = 0; k < n; ++k, ++updates) {
        (void)guarded_step(h, allocations);
      }
    };
    run(20);
    h.in.requests.emergency_stop = EmergencyStopRequest{SafetyStopCategory::kNone, OperatorName("alice")};
    run(400);  // SS1, escalation by timeout
    h.in.tensions->t(0) = 2.0 * h.cell.tension.trip;
    h.in.tensions->t(1) = 0.0;  // cable failure
    h.in.tensions->status[2] = TensionStatus::kFault;
    h.in.drives.fault_bits[3] = 0x8;
    h.in.setpoint->pose.position.z() = 100.0;
    h.in.setpoint->twist.setConstant(10.0);
    h.in.payload->mass = 1e4;
    h.in.magnet_on[0] = true;
    h.in.payload->payload_mass = 1e4;
    h.in.tda_feasible = false;
    h.in.teleop_active = true;
    h.muted.fill(true);
    h.in.services[1].alive = false;
    h.in.topics[0].deadline_missed = true;
    run(150);
    h.in.pose_estimate->valid = false;
    h.in.pose_estimate->pose.position.x() = std::numeric_limits<double>::quiet_NaN();
    h.in.drives.motor_speed(0) = std::numeric_limits<double>::infinity();
    run(100);
    h.in.requests.reset = ResetRequest{OperatorName("bob")};
    h.in.requests.acknowledge = OperatorName("bob");
    run(1);
    EXPECT_EQ(h.out.reset_result, ResetResult::kRefusedCauseActive);
    EXPECT_EQ(h.out.state, SafetyStateKind::kFault);
    EXPECT_GT(h.out.cause_count, 15u);  // ROWC: no force sensors, no magnets
    EXPECT_EQ(allocations, 0) << "over " << updates << " updates";
  }
}

}  // namespace
}  // namespace cdpr
