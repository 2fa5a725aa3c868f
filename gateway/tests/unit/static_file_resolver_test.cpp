#include "cdpr/gateway/static_file_resolver.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace cdpr::gateway {
namespace {

class StaticFileResolverTest : public ::testing::Test {
protected:
  void SetUp() override {
    base_ = std::filesystem::temp_directory_path() / ("cdpr_resolver_" + std::to_string(::getpid()));
    root_ = base_ / "hmi";
    std::filesystem::create_directories(root_ / "docs");
    std::ofstream(root_ / "index.html") << "x";
    std::ofstream(root_ / "docs" / "index.html") << "x";
    std::ofstream(root_ / "model.GLB") << "x";
    std::ofstream(base_ / "secret") << "x";
  }
  void TearDown() override { std::filesystem::remove_all(base_); }

  std::filesystem::path base_;
  std::filesystem::path root_;
};

TEST_F(StaticFileResolverTest, DirectoriesMapToTheirIndex) {
  const StaticFileResolver resolver(root_);
  const auto root = resolver.resolve("/");
  ASSERT_TRUE(std::holds_alternative<StaticFileResolver::Found>(root));
  EXPECT_EQ(std::get<StaticFileResolver::Found>(root).path.filename(), "index.html");
  EXPECT_TRUE(std::holds_alternative<StaticFileResolver::Found>(resolver.resolve("/docs/")));
  EXPECT_TRUE(std::holds_alternative<StaticFileResolver::Found>(resolver.resolve("/docs?x=1")));
}

TEST_F(StaticFileResolverTest, RefusesTraversal) {
  const StaticFileResolver resolver(root_);
  for (const char* target : {"/../secret", "/docs/../../secret", "/%2E%2E/secret", "/..%2fsecret", "/a\\..\\secret",
                             "/%00", "relative", "/%zz"}) {
    EXPECT_TRUE(std::holds_alternative<StaticFileResolver::Forbidden>(resolver.resolve(target))) << target;
  }
  EXPECT_TRUE(std::holds_alternative<StaticFileResolver::NotFound>(resolver.resolve("/missing.js")));
}

TEST_F(StaticFileResolverTest, MimeTypes) {
  EXPECT_EQ(mime_type_for("a.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mime_type_for("a.wasm"), "application/wasm");
  EXPECT_EQ(mime_type_for("model.GLB"), "model/gltf-binary");
  EXPECT_EQ(mime_type_for("blob"), "application/octet-stream");
}

TEST_F(StaticFileResolverTest, MissingRootThrows) {
  EXPECT_THROW(StaticFileResolver(base_ / "nope"), std::invalid_argument);
}

} // namespace
} // namespace cdpr::gateway
