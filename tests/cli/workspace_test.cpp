// CLI tests of `cdpr workspace`.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <png.h>

#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;

std::filesystem::path temp(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("cdpr_ws_test_" + std::to_string(::getpid()) + "_" + name);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CliWorkspace, JsonListsEveryPointAndRemovingACableShrinksIt) {
  const auto path = temp("romp.json");
  const auto r = run_cdpr("workspace --cell romp --tmax 2667 --step 0.4 --json --out " + path.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = r.json();
  const auto file = nlohmann::json::parse(slurp(path));
  EXPECT_EQ(file["points"].size(), file["total"].get<std::size_t>());
  EXPECT_GT(file["feasible_count"].get<int>(), 0);
  EXPECT_EQ(summary["feasible_count"], file["feasible_count"]);
  const auto broken = run_cdpr("workspace --cell romp --tmax 2667 --step 0.4 --without-cable 1 --json --out " +
                               path.string());
  ASSERT_EQ(broken.exit_code, 0) << broken.err;
  EXPECT_LT(broken.json()["feasible_count"].get<int>(), summary["feasible_count"].get<int>());
  EXPECT_EQ(broken.json()["removed_cable"].get<int>(), 1);
  std::filesystem::remove(path);
}

TEST(CliWorkspace, WritesReadableSvgPngAndPly) {
  const auto svg = temp("rowc.svg");
  auto r = run_cdpr("workspace --cell rowc --step 0.05 --out " + svg.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = slurp(svg);
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_NE(s.find("x [m]"), std::string::npos);
  EXPECT_NE(s.find("feasible"), std::string::npos);
  EXPECT_NE(s.find("</svg>"), std::string::npos);

  const auto png = temp("rowc.png");
  r = run_cdpr("workspace --cell rowc --step 0.05 --orientation 0,0,5 --out " + png.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string p = slurp(png);
  ASSERT_GT(p.size(), 100u);
  EXPECT_EQ(p.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_NE(p.find("IHDR"), std::string::npos);
  EXPECT_NE(p.find("IEND"), std::string::npos);

  const auto ply = temp("rowc.ply");
  r = run_cdpr("workspace --cell rowc --step 0.1 --out " + ply.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string y = slurp(ply);
  EXPECT_EQ(y.rfind("ply\nformat ascii 1.0", 0), 0u);
  EXPECT_NE(y.find("end_header"), std::string::npos);
  for (const auto& f : {svg, png, ply}) std::filesystem::remove(f);
}

// The PNG is compressed (libpng) and libpng reads it back: the size of the image the tool drew, the
// legend's and the slices' colours present, white background, under 100 KB.
TEST(CliWorkspace, PngIsCompressedAndLibpngReadsItBack) {
  const auto png = temp("romp.png");
  const auto r = run_cdpr("workspace --cell romp --step 0.2 --out " + png.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto bytes = std::filesystem::file_size(png);
  EXPECT_LT(bytes, 100u * 1024u);

  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_NE(png_image_begin_read_from_file(&image, png.c_str()), 0) << image.message;
  EXPECT_EQ(image.format & PNG_FORMAT_FLAG_COLOR, static_cast<png_uint_32>(PNG_FORMAT_FLAG_COLOR));
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> rgb(PNG_IMAGE_SIZE(image));
  ASSERT_NE(png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr), 0) << image.message;
  EXPECT_GT(image.width, 300u);
  EXPECT_GT(image.height, 200u);
  // Uncompressed RGB would be 3 bytes a pixel; the file is at least ten times smaller.
  EXPECT_LT(bytes * 10, static_cast<std::uintmax_t>(image.width) * image.height * 3);
  std::size_t white = 0, green = 0, grey = 0;
  for (std::size_t k = 0; k + 2 < rgb.size(); k += 3) {
    const std::uint32_t c = (static_cast<std::uint32_t>(rgb[k]) << 16) | (rgb[k + 1] << 8) | rgb[k + 2];
    white += c == 0xffffff;
    green += c == 0x3a9d3a;  // feasible
    grey += c == 0xe3e3e3;   // not feasible
  }
  EXPECT_GT(white, rgb.size() / 3 / 4);
  EXPECT_GT(green, 1000u);
  EXPECT_GT(grey, 100u);
  std::filesystem::remove(png);
}

TEST(CliWorkspace, BadArgumentsAreUsageErrors) {
  for (const char* args : {"workspace --cell rowc --out /tmp/x.bmp", "workspace --cell rowc --step 0 --out /tmp/x.json",
                           "workspace --cell rowc --without-cable 9 --out /tmp/x.json",
                           "workspace --cell rowc --orientation 1,2 --out /tmp/x.json"}) {
    const auto r = run_cdpr(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty());
  }
}

}  // namespace
