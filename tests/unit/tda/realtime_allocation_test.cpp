// The per-cycle calls of the tda area allocate nothing.
//
// Two independent proofs: Eigen's runtime malloc guard (EIGEN_RUNTIME_NO_MALLOC, which only sees
// Eigen code inlined into this translation unit), and a count of every malloc / operator new made
// by the whole process while the calls run (malloc is interposed in this test executable and
// forwarded to glibc's __libc_malloc), which also covers the library code compiled without the
// guard and any std container.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include <Eigen/Core>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "cdpr/tda/tension_distributor.hpp"
#include "cdpr/tda/wrench_feasibility.hpp"
#include "cdpr/tda/wrench_feasible_workspace.hpp"
#include "tda_fixture.hpp"

extern "C" void* __libc_malloc(std::size_t size);  // glibc

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

extern "C" void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

namespace cdpr {
namespace {

class AllocationGuard {
 public:
  AllocationGuard() {
    g_allocations = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    g_counting = true;
  }
  ~AllocationGuard() {
    g_counting = false;
    Eigen::internal::set_is_malloc_allowed(true);
  }
  [[nodiscard]] long count() const { return g_allocations.load(); }
};

TEST(RealtimeAllocation, InterpositionCountsAllocations) {
  long n = 0;
  {
    AllocationGuard guard;
    void* p = std::malloc(16);
    n = guard.count();
    std::free(p);
  }
  EXPECT_GE(n, 1) << "the malloc counter must see allocations, or this test proves nothing";
}

TEST(RealtimeAllocation, EverySolverCallIsAllocationFree) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  TdaInput in = tda_test::rowc_input(cell, tda_test::rowc_path_pose(1.3), geometry,
                                     tda_test::jet_reaction(), TdaMethod::kBarycenter);
  const TdaMethod methods[] = {TdaMethod::kPseudoInverse, TdaMethod::kClosedForm,
                               TdaMethod::kClosedFormImproved, TdaMethod::kBarycenter,
                               TdaMethod::kStiffnessOriented};
  TdaStatus statuses[5];
  FeasibilityResult fr;
  FeasibilityStatus fs[3];
  StaticCheckOptions check = StaticCheckOptions::from_cell(cell);
  Pose pose = tda_test::rowc_path_pose(1.4);
  TdaInput infeasible = in;
  infeasible.wrench(1) += 500.0;
  TdaStatus infeasible_status;
  long count = 0;
  {
    AllocationGuard guard;
    for (int k = 0; k < 5; ++k) {
      in.settings.method = methods[k];
      statuses[k] = tda.solve(in, out);
    }
    in.settings.selection = SotdaSelection::kGrid;
    in.settings.grid_resolution = 20;
    statuses[4] = tda.solve(in, out);
    infeasible_status = tda.solve(infeasible, out);  // includes the blocking-cable simplex
    fs[0] = check_wrench_feasibility(in.W, in.wrench, in.t_min, in.t_max, fr);
    fs[1] = check_wrench_feasibility(in.W, in.wrench, in.t_min, in.t_max, fr, without_cable(3));
    fs[2] = check_pose_feasibility(cell, pose, check, geometry, fr);
    count = guard.count();
  }
  EXPECT_EQ(count, 0);
  // The direct methods may leave the bounds at this pose (a reported failure, not a solution);
  // the polygon methods must solve.
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(statuses[k] == TdaStatus::kOk || statuses[k] == TdaStatus::kOutOfBounds);
  }
  EXPECT_EQ(statuses[3], TdaStatus::kOk);
  EXPECT_EQ(statuses[4], TdaStatus::kOk);
  EXPECT_EQ(infeasible_status, TdaStatus::kInfeasible);
  EXPECT_EQ(fs[0], FeasibilityStatus::kFeasible);
  EXPECT_EQ(fs[2], FeasibilityStatus::kFeasible);
  (void)check_wrench_feasibility_lp(in.W, in.wrench, in.t_min, in.t_max);
}

}  // namespace
}  // namespace cdpr
