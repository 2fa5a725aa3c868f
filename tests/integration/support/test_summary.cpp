#include "cdpr/integration/test_summary.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "cdpr/integration/test_environment.hpp"

namespace cdpr::integration {
namespace {

nlohmann::json vector_json(const CableVector& v) {
  nlohmann::json array = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) array.push_back(v(i));
  return array;
}

}  // namespace

TestSummary::TestSummary() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  test_name_ = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "NoTest";
  for (char& c : test_name_) {
    if (c == '/') c = '_';
  }
  path_ = results_dir() / (test_name_ + ".json");
  json_["test"] = test_name_;
}

TestSummary::~TestSummary() {
  try {
    write();
  } catch (...) {
    // A summary must never turn a test result into a crash.
  }
}

void TestSummary::add_truth(const std::string& key, const TruthStats& stats, const Vec3& from) {
  nlohmann::json& j = json_[key];
  j["samples"] = stats.samples;
  if (stats.samples == 0) return;
  j["tension_min_n"] = vector_json(stats.tension_min);
  j["tension_max_n"] = vector_json(stats.tension_max);
  j["tension_min_overall_n"] = stats.tension_min.minCoeff();
  j["tension_max_overall_n"] = stats.tension_max.maxCoeff();
  j["any_slack"] = stats.any_slack();
  j["max_excursion_m"] = stats.max_excursion(from);
  j["z_min_m"] = stats.position_min.z();
  j["z_max_m"] = stats.position_max.z();
}

void TestSummary::write() const {
  std::filesystem::create_directories(path_.parent_path());
  nlohmann::json out = json_;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  out["passed"] = info != nullptr ? !info->result()->Failed() : true;
  std::ofstream file(path_);
  file << out.dump(2) << "\n";
}

}  // namespace cdpr::integration
