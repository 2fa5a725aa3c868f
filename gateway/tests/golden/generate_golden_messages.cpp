// cdpr-gateway-golden-generator <output dir>: writes the golden HMI messages (<name>.pb), the
// FileDescriptorSet of hmi.proto (hmi.fds) and manifest.json. Regenerate tests/data/hmi with
//   cdpr-gateway-golden-generator tests/data/hmi
// after changing hmi.proto or the example messages; gateway_unit_tests fails until you do.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cdpr/gateway/channel_catalog.hpp"
#include "golden_catalog.hpp"

namespace {

void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!file) {
    throw std::runtime_error("cannot write " + path.string());
  }
}

} // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: cdpr-gateway-golden-generator <output dir>\n";
    return EXIT_FAILURE;
  }
  try {
    const std::filesystem::path directory = argv[1];
    std::filesystem::create_directories(directory);
    const auto messages = cdpr::gateway::testing::golden_messages();
    for (const auto& golden : messages) {
      write_file(directory / (golden.name + ".pb"), golden.message->SerializeAsString());
    }
    write_file(directory / cdpr::gateway::testing::golden_descriptor_set_file, cdpr::gateway::hmi_descriptor_set());
    write_file(directory / cdpr::gateway::testing::golden_manifest_file,
               cdpr::gateway::testing::golden_manifest(messages));
    std::cout << "wrote " << messages.size() << " golden messages to " << directory << "\n";
    return EXIT_SUCCESS;
  } catch (const std::exception& error) {
    std::cerr << "cdpr-gateway-golden-generator: " << error.what() << "\n";
    return EXIT_FAILURE;
  }
}
