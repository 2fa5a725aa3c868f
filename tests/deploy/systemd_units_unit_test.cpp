// The systemd unit generator of the launcher (services/launcher systemd_units.hpp) on a small plan.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cdpr/launcher/systemd_units.hpp"

namespace cdpr::launcher {
namespace {

bool has_line(const std::string& text, const std::string& line) {
  return text.find("\n" + line + "\n") != std::string::npos;
}

std::vector<ServiceLaunch> small_plan() {
  return {{"sim", "cdpr-sim", {"--cell", "/etc/cdpr/cell.textproto", "--partition", kSystemdPartition, "--rt-priority", "80"}},
          {"safety", "cdpr-safety", {"--services", "drives,control", "--rt-priority", "78"}},
          {"gateway", "cdpr-gateway", {"--bind", "0.0.0.0", "--tokens", "/etc/cdpr/gateway tokens"}}};
}

TEST(SystemdUnits, ArgumentsAreEscapedAsSystemdReadsThem) {
  EXPECT_EQ(systemd_argument("--cell"), "--cell");
  EXPECT_EQ(systemd_argument(kSystemdPartition), kSystemdPartition);
  EXPECT_EQ(systemd_argument("50%"), "50%%");
  EXPECT_EQ(systemd_argument("$HOME"), "$$HOME");
  EXPECT_EQ(systemd_argument("a b"), "\"a b\"");
  EXPECT_EQ(systemd_argument("say \"hi\""), "\"say \\\"hi\\\"\"");
  EXPECT_EQ(systemd_argument(""), "\"\"");
}

TEST(SystemdUnits, OneNotifyServicePerPlannedProcessAndATarget) {
  const auto units = systemd_units(small_plan(), {.prefix = "/usr", .default_partition = "romp"});
  ASSERT_EQ(units.size(), 4U);
  EXPECT_EQ(units[0].name, "cdpr-sim.service");
  EXPECT_EQ(units[1].name, "cdpr-safety.service");
  EXPECT_EQ(units[2].name, "cdpr-gateway.service");
  EXPECT_EQ(units[3].name, "cdpr.target");

  const std::string& sim = units[0].text;
  EXPECT_TRUE(has_line(sim, "ExecStart=/usr/bin/cdpr-sim --cell /etc/cdpr/cell.textproto --partition ${CDPR_PARTITION} "
                            "--rt-priority 80")) << sim;
  EXPECT_TRUE(has_line(sim, "Restart=no")) << sim;
  EXPECT_TRUE(has_line(sim, "Type=notify"));
  EXPECT_TRUE(has_line(sim, "WatchdogSec=10s"));
  EXPECT_TRUE(has_line(sim, "Environment=CDPR_PARTITION=romp"));
  EXPECT_TRUE(has_line(sim, "CPUSchedulingPolicy=fifo"));
  EXPECT_TRUE(has_line(sim, "CPUSchedulingPriority=80"));
  EXPECT_TRUE(has_line(sim, "LimitRTPRIO=80"));
  EXPECT_TRUE(has_line(sim, "LimitMEMLOCK=infinity"));
  EXPECT_TRUE(has_line(sim, "After=network-online.target")) << "the first service waits for nothing of the cell";

  const std::string& safety = units[1].text;
  EXPECT_TRUE(has_line(safety, "Restart=on-failure")) << safety;
  EXPECT_TRUE(has_line(safety, "After=network-online.target cdpr-sim.service")) << safety;
  EXPECT_TRUE(has_line(safety, "CPUSchedulingPriority=78"));
  EXPECT_NE(safety.find("latched"), std::string::npos) << "the unit says why a restart is safe";

  const std::string& gateway = units[2].text;
  EXPECT_TRUE(has_line(gateway, "ExecStart=/usr/bin/cdpr-gateway --bind 0.0.0.0 --tokens \"/etc/cdpr/gateway tokens\""))
      << gateway;
  EXPECT_EQ(gateway.find("CPUSchedulingPolicy"), std::string::npos) << "no SCHED_FIFO without --rt-priority";
  EXPECT_TRUE(has_line(gateway, "After=network-online.target cdpr-safety.service"));

  EXPECT_TRUE(has_line(units[3].text,
                       "Wants=network-online.target cdpr-sim.service cdpr-safety.service cdpr-gateway.service"))
      << units[3].text;
}

}  // namespace
}  // namespace cdpr::launcher
