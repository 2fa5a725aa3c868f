#include "cdpr/runtime/dds/domain_config.hpp"

#include <unistd.h>

#include <array>
#include <charconv>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace cdpr::runtime::dds {
namespace {

std::optional<std::string> environment(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return std::nullopt;
  return std::string(value);
}

std::optional<std::filesystem::path> executable_directory() {
  std::array<char, 4096> buffer{};
  const ssize_t length = ::readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (length <= 0) return std::nullopt;
  return std::filesystem::path(std::string(buffer.data(), static_cast<std::size_t>(length))).parent_path();
}

std::uint32_t parse_domain_id(std::string_view text, std::string_view origin) {
  std::uint32_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value > kMaxDomainId) {
    throw std::invalid_argument(std::string(origin) + " = \"" + std::string(text) +
                                "\": expected a DDS domain id in [0, " +
                                std::to_string(kMaxDomainId) + "]");
  }
  return value;
}

}  // namespace

std::uint32_t resolve_domain_id(std::optional<std::uint32_t> from_command_line) {
  if (from_command_line) {
    if (*from_command_line > kMaxDomainId) {
      throw std::invalid_argument("--domain = " + std::to_string(*from_command_line) +
                                  ": expected a DDS domain id in [0, " + std::to_string(kMaxDomainId) + "]");
    }
    return *from_command_line;
  }
  if (const auto value = environment("CDPR_DOMAIN")) return parse_domain_id(*value, "CDPR_DOMAIN");
  return 0;
}

std::optional<std::filesystem::path> find_local_config() {
  std::error_code error;
  if (const auto directory = executable_directory()) {
    for (const auto& candidate : {*directory / "cyclonedds" / "local.xml",
                                  *directory / ".." / "share" / "cdpr" / "cyclonedds" / "local.xml"}) {
      if (std::filesystem::is_regular_file(candidate, error)) {
        return std::filesystem::weakly_canonical(candidate, error);
      }
    }
  }
#ifdef CDPR_CYCLONEDDS_SOURCE_DIR
  const std::filesystem::path source_tree = std::filesystem::path(CDPR_CYCLONEDDS_SOURCE_DIR) / "local.xml";
  if (std::filesystem::is_regular_file(source_tree, error)) return source_tree;
#endif
  return std::nullopt;
}

DomainConfig domain_config_from_file(std::uint32_t domain_id, const std::filesystem::path& xml_file) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(xml_file, error)) {
    throw std::invalid_argument("Cyclone DDS configuration " + xml_file.string() + ": no such file");
  }
  const std::filesystem::path absolute = std::filesystem::absolute(xml_file, error);
  return DomainConfig{domain_id, "file://" + absolute.string(), absolute.string()};
}

DomainConfig resolve_domain_config(std::optional<std::uint32_t> from_command_line) {
  const std::uint32_t domain_id = resolve_domain_id(from_command_line);
  if (const auto uri = environment("CYCLONEDDS_URI")) {
    return DomainConfig{domain_id, "", "CYCLONEDDS_URI=" + *uri};
  }
  if (const auto file = environment("CDPR_CYCLONEDDS_CONFIG")) {
    DomainConfig config = domain_config_from_file(domain_id, *file);
    config.origin = "CDPR_CYCLONEDDS_CONFIG=" + config.origin;
    return config;
  }
  if (const auto local = find_local_config()) return domain_config_from_file(domain_id, *local);
  return DomainConfig{domain_id, "", "Cyclone DDS defaults (no local.xml found)"};
}

}  // namespace cdpr::runtime::dds
