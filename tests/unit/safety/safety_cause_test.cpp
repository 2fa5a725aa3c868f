// The vocabulary: 1:1 with idl/dds/safety.idl, the cell cause codes, operator names, texts.
#include "cdpr/safety/safety_cause.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace cdpr {
namespace {

TEST(SafetyCause, EnumerationsMirrorTheIdlOrder) {
  // Values of idl/dds/safety.idl (enumerators count from 0 in declaration order).
  EXPECT_EQ(static_cast<int>(SafetyStateKind::kNormal), 0);
  EXPECT_EQ(static_cast<int>(SafetyStateKind::kFault), 3);
  EXPECT_EQ(static_cast<int>(SafetyStopCategory::kNone), 0);
  EXPECT_EQ(static_cast<int>(SafetyStopCategory::kSto), 1);
  EXPECT_EQ(static_cast<int>(SafetyStopCategory::kSs1), 2);
  const char* idl[] = {"EMERGENCY_STOP", "SERVICE_LOST", "DEADLINE_MISSED", "TENSION_LOW",
                       "TENSION_HIGH",   "SPEED",        "WORKSPACE",       "PAYLOAD",
                       "CABLE_FAILURE",  "TDA_INFEASIBLE", "DRIVE_FAULT",   "SENSOR_FAULT",
                       "POSE_ESTIMATE",  "OTHER"};
  ASSERT_EQ(std::size(idl), kSafetyCauseCodeCount);
  for (std::size_t i = 0; i < kSafetyCauseCodeCount; ++i) {
    EXPECT_STREQ(to_string(static_cast<SafetyCauseCode>(i)), idl[i]);
  }
}

TEST(SafetyCause, CellCauseCodesIncludeThoseOfTheCellFiles) {
  std::set<std::string> codes;
  for (std::size_t i = 0; i < kSafetyCauseCodeCount; ++i) {
    codes.insert(cell_cause_code(static_cast<SafetyCauseCode>(i)));
  }
  EXPECT_EQ(codes.size(), kSafetyCauseCodeCount);
  for (const char* used : {"over_tension", "cable_failure", "drive_fault", "service_lost",
                           "slack_cable", "workspace_limit", "speed_limit", "payload_limit",
                           "tda_infeasible"}) {
    EXPECT_EQ(codes.count(used), 1u) << used;
  }
}

TEST(SafetyCause, OperatorNameIsTruncatedInItsFixedBuffer) {
  const OperatorName a("alice");
  EXPECT_EQ(a.view(), "alice");
  const OperatorName longer(std::string(40, 'x'));
  EXPECT_EQ(longer.view().size(), kOperatorNameCapacity - 1);
  EXPECT_TRUE(OperatorName().empty());
}

TEST(SafetyCause, TextsNameQuantityValueAndLimit) {
  SafetyCause c;
  c.code = SafetyCauseCode::kTensionHigh;
  c.cable = 2;
  c.value = 5120.0;
  c.limit = 5000.0;
  EXPECT_EQ(describe(c), "Cable 3 tension 5120 N is above the trip limit 5000 N");
  c.code = SafetyCauseCode::kEmergencyStop;
  c.operator_name.assign("alice");
  EXPECT_EQ(describe(c), "Operator e-stop pressed by alice");
  c.code = SafetyCauseCode::kDeadlineMissed;
  c.topic = SafetyTopic::kDriveCommand;
  c.value = 0.012;
  c.limit = 0.010;
  EXPECT_EQ(describe(c), "The control service stopped responding (no DriveCommand for 12 ms)");
  c.code = SafetyCauseCode::kTdaInfeasible;
  EXPECT_EQ(describe(c),
            "The cables cannot hold the platform within their tension limits (tension distribution "
            "infeasible)");
  // A small buffer truncates, NUL-terminated.
  std::array<char, 10> small{};
  c.code = SafetyCauseCode::kTensionHigh;
  EXPECT_EQ(describe(c, small), 9u);
  EXPECT_STREQ(small.data(), "Cable 3 t");
}

}  // namespace
}  // namespace cdpr
