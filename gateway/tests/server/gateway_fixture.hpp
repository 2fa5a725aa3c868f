#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "cdpr/gateway/gateway_server.hpp"
#include "foxglove_test_client.hpp"
#include "synthetic_cell_source.hpp"

namespace cdpr::gateway::testing {

using namespace std::chrono_literals;

// A GatewayServer on an ephemeral loopback port, fed by a SyntheticCellSource, with a temporary
// token file: viewer "vera", operators "olga" and "otto", maintainer "max".
class GatewayFixture : public ::testing::Test {
protected:
  struct Connected {
    std::unique_ptr<FoxgloveTestClient> client;
    nlohmann::json server_info;
    nlohmann::json advertise;
    [[nodiscard]] std::uint32_t channel(const std::string& topic) const {
      return FoxgloveTestClient::channel_id(advertise, topic);
    }
  };

  void SetUp() override { start_server(GatewayOptions{}, SyntheticCellSource::Options{}); }
  void TearDown() override {
    if (server_) {
      server_->stop();
    }
    std::error_code ignored;
    std::filesystem::remove_all(directory_, ignored);
  }

  void start_server(GatewayOptions options, SyntheticCellSource::Options source_options) {
    if (server_) {
      server_->stop();
      server_.reset();
    }
    source_ = std::make_unique<SyntheticCellSource>(source_options);
    directory_ = std::filesystem::temp_directory_path() /
                 ("cdpr_gateway_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    std::filesystem::create_directories(directory_);
    std::mt19937_64 random(20240610U + counter_);
    const auto token = [&] { return "t" + std::to_string(random()) + std::to_string(random()); };
    viewer_token_ = token();
    operator_token_ = token();
    second_operator_token_ = token();
    maintainer_token_ = token();
    const auto token_file = directory_ / "tokens";
    std::ofstream(token_file) << "# test tokens\n"
                              << "viewer vera " << viewer_token_ << "\n"
                              << "operator olga " << operator_token_ << "\n"
                              << "operator otto " << second_operator_token_ << "\n"
                              << "maintainer max " << maintainer_token_ << "\n";
    std::filesystem::permissions(token_file,
                                 std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    token_file_ = token_file;
    options.bind_address = "127.0.0.1";
    options.port = 0;
    if (audit_) {
      options.audit = AuditOptions{directory_ / "audit.jsonl", 1024 * 1024, 2};
    }
    server_ = std::make_unique<GatewayServer>(options, TokenStore::load_file(token_file), *source_);
    server_->start();
  }

  // Connects with `token`, reads serverInfo and advertise.
  Connected connect(const std::string& token) {
    auto result = FoxgloveTestClient::connect(server_->port(), token);
    Connected connected;
    if (!result.client) {
      ADD_FAILURE() << "connect failed: " << result.error << " (HTTP " << result.http_status << ")";
      return connected;
    }
    connected.client = std::move(result.client);
    auto info = connected.client->read_op("serverInfo", 5s);
    auto advertise = connected.client->read_op("advertise", 5s);
    EXPECT_TRUE(info && advertise);
    if (info && advertise) {
      connected.server_info = *info;
      connected.advertise = *advertise;
    }
    return connected;
  }

  // Advertises client channel 1 on `topic` with the right schema.
  static void advertise_client_topic(Connected& connected, const std::string& topic, const std::string& schema) {
    ASSERT_TRUE(connected.client->advertise(1, topic, schema));
  }

  std::unique_ptr<SyntheticCellSource> source_;
  std::unique_ptr<GatewayServer> server_;
  std::filesystem::path directory_;
  std::filesystem::path token_file_;
  bool audit_ = false; // set before start_server: an audit trail in directory_/audit.jsonl
  std::string viewer_token_;
  std::string operator_token_;
  std::string second_operator_token_;
  std::string maintainer_token_;
  inline static int counter_ = 0;
};

} // namespace cdpr::gateway::testing
