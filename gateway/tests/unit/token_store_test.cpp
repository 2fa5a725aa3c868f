#include "cdpr/gateway/token_store.hpp"

#include <gtest/gtest.h>

namespace cdpr::gateway {
namespace {

TEST(TokenStore, ParsesRoleNameTokenLinesAndSkipsCommentsAndBlanks) {
  const auto store = TokenStore::parse("# comment\n\nviewer vera 0123456789abcdef\n"
                                       "operator\tolga   fedcba9876543210xyz\r\n"
                                       "maintainer max m-0123456789abcdef\n",
                                       "test");
  EXPECT_EQ(store.size(), 3U);
  const auto olga = store.authenticate("fedcba9876543210xyz");
  ASSERT_TRUE(olga);
  EXPECT_EQ(olga->role, Role::operator_);
  EXPECT_EQ(olga->name, "olga");
  EXPECT_TRUE(olga->authenticated);
  EXPECT_EQ(store.authenticate("m-0123456789abcdef")->role, Role::maintainer);
}

TEST(TokenStore, SemicolonSeparatesEntriesAsInTheEnvironmentVariable) {
  const auto store = TokenStore::parse("viewer a 0123456789abcdef;operator b 1123456789abcdef", "$CDPR_GATEWAY_TOKENS");
  EXPECT_EQ(store.size(), 2U);
  EXPECT_EQ(store.authenticate("1123456789abcdef")->name, "b");
}

TEST(TokenStore, RejectsWrongAndPrefixTokens) {
  const auto store = TokenStore::parse("viewer vera 0123456789abcdef\n", "test");
  EXPECT_FALSE(store.authenticate("0123456789abcde"));
  EXPECT_FALSE(store.authenticate("0123456789abcdefg"));
  EXPECT_FALSE(store.authenticate(""));
}

TEST(TokenStore, ErrorsNameTheEntryAndNeverTheToken) {
  try {
    (void)TokenStore::parse("viewer vera 0123456789abcdef\nadmin root 0123456789abcdXX\n", "tokens.txt");
    FAIL();
  } catch (const std::invalid_argument& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("tokens.txt: entry 2"), std::string::npos) << message;
    EXPECT_NE(message.find("admin"), std::string::npos) << message;
  }
  try {
    (void)TokenStore::parse("viewer vera short-secret\n", "tokens.txt");
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()).find("short-secret"), std::string::npos) << error.what();
  }
  EXPECT_THROW((void)TokenStore::parse("viewer vera\n", "t"), std::invalid_argument);
  EXPECT_THROW((void)TokenStore::parse("viewer ve/ra 0123456789abcdef\n", "t"), std::invalid_argument);
}

TEST(TokenStore, DuplicateTokensAreRejectedAlsoWhenMerging) {
  EXPECT_THROW((void)TokenStore::parse("viewer a 0123456789abcdef\noperator b 0123456789abcdef\n", "t"),
               std::invalid_argument);
  auto store = TokenStore::parse("viewer a 0123456789abcdef\n", "file");
  EXPECT_THROW(store.merge(TokenStore::parse("operator b 0123456789abcdef\n", "env")), std::invalid_argument);
}

TEST(TokenStore, MissingFileThrows) {
  EXPECT_THROW((void)TokenStore::load_file("/nonexistent/cdpr/tokens"), std::runtime_error);
}

} // namespace
} // namespace cdpr::gateway
