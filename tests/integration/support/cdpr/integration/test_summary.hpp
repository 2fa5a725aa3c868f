#pragma once
// TestSummary: the JSON summary of one integration test, written to
// results_dir()/<Suite>.<Test>.json when it goes out of scope (also when the test failed: the file
// says "passed": false). Put whatever is meaningful: cycles run, tension min/max, excursions, rates.
//
//   TestSummary summary;
//   summary["cycles"] = 1000;
//   summary.add_truth("hold", loop.truth_stats(), start_position);

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cdpr/integration/drive_loop.hpp"

namespace cdpr::integration {

class TestSummary {
 public:
  TestSummary();
  ~TestSummary();
  TestSummary(const TestSummary&) = delete;
  TestSummary& operator=(const TestSummary&) = delete;

  nlohmann::json& operator[](const std::string& key) { return json_[key]; }
  // Tension min/max per cable, slack flags and the position excursion from `from` [m].
  void add_truth(const std::string& key, const TruthStats& stats, const Vec3& from);
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  void write() const;

 private:
  std::string test_name_;
  std::filesystem::path path_;
  nlohmann::json json_;
};

}  // namespace cdpr::integration
