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

struct PngImage {
  png_uint_32 width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 bytes a pixel
};

// Reads `path` back through libpng's simplified API as 8-bit RGB.
PngImage read_png(const std::filesystem::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  PngImage out;
  if (png_image_begin_read_from_file(&image, path.c_str()) == 0) {
    ADD_FAILURE() << path << ": " << image.message;
    return out;
  }
  EXPECT_EQ(image.format & PNG_FORMAT_FLAG_COLOR, static_cast<png_uint_32>(PNG_FORMAT_FLAG_COLOR));
  image.format = PNG_FORMAT_RGB;
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) == 0) {
    ADD_FAILURE() << path << ": " << image.message;
    return out;
  }
  out.width = image.width;
  out.height = image.height;
  return out;
}

std::size_t count_colour(const PngImage& image, std::uint32_t colour) {
  std::size_t n = 0;
  for (std::size_t k = 0; k + 2 < image.rgb.size(); k += 3) {
    const std::uint32_t c = (static_cast<std::uint32_t>(image.rgb[k]) << 16) |
                            (static_cast<std::uint32_t>(image.rgb[k + 1]) << 8) | image.rgb[k + 2];
    n += c == colour;
  }
  return n;
}

// The PNG is compressed (libpng) and libpng reads it back: the ROMP map at 0.2 m (1105 x 742
// pixels, 2.46 MB as raw RGB) is below 100 KB; with a lower tension limit both the feasible
// (green) and the infeasible (grey) cells are drawn on a white background.
TEST(CliWorkspace, PngIsCompressedAndLibpngReadsItBack) {
  const auto png = temp("romp.png");
  auto r = run_cdpr("workspace --cell romp --step 0.2 --out " + png.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto bytes = std::filesystem::file_size(png);
  EXPECT_LT(bytes, 100u * 1024u);
  const PngImage full = read_png(png);
  EXPECT_EQ(full.width, 1105u);
  EXPECT_EQ(full.height, 742u);
  EXPECT_LT(bytes * 10, static_cast<std::uintmax_t>(full.width) * full.height * 3);
  EXPECT_GT(count_colour(full, 0x3a9d3a), 10000u);  // every point feasible: green slices

  r = run_cdpr("workspace --cell romp --step 0.2 --tmax 1200 --out " + png.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PngImage limited = read_png(png);
  ASSERT_EQ(limited.rgb.size(), static_cast<std::size_t>(limited.width) * limited.height * 3);
  EXPECT_GT(count_colour(limited, 0xffffff), limited.rgb.size() / 3 / 4);  // background
  EXPECT_GT(count_colour(limited, 0x3a9d3a), 10000u);                      // feasible
  EXPECT_GT(count_colour(limited, 0xe3e3e3), 10000u);                      // not feasible
  EXPECT_LT(count_colour(limited, 0x3a9d3a), count_colour(full, 0x3a9d3a));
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
