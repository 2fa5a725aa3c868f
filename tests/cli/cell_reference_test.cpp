// `cdpr cell-reference`: the cell file reference is generated from cell.proto's comments and the
// checked-in docs/cell-file.md is the current output (regenerate: `cdpr cell-reference --out
// docs/cell-file.md`).

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "cli_runner.hpp"

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(CellReference, DocumentsEveryMessageAndFieldOfTheSchema) {
  const auto result = cdpr::test::run_cdpr("cell-reference");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (const char* text : {"### `CellFile`", "### `CalibrationFile`", "| `mass_kg` |", "KINEMATIC_MODEL_PULLEYS"}) {
    EXPECT_NE(result.out.find(text), std::string::npos) << text;
  }
  EXPECT_EQ(result.out.find("| `` |"), std::string::npos) << "a field without a name";
}

TEST(CellReference, CheckedInReferenceIsCurrent) {
  const auto result = cdpr::test::run_cdpr("cell-reference");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.out, read_file(std::string(CDPR_SOURCE_DIR) + "/docs/cell-file.md"))
      << "docs/cell-file.md is out of date: run `cdpr cell-reference --out docs/cell-file.md`";
}

TEST(CellReference, MissingDescriptorIsAClearError) {
  const auto result = cdpr::test::run_cdpr("cell-reference --descriptor /nonexistent/cell.fds");
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("/nonexistent/cell.fds"), std::string::npos) << result.err;
}

}  // namespace
