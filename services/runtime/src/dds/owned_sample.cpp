#include "cdpr/runtime/dds/owned_sample.hpp"

#include <dds/dds.h>

#include <new>

namespace cdpr::runtime::dds::detail {

void free_sample_contents(void* sample, const dds_topic_descriptor_t* descriptor) noexcept {
  dds_sample_free(sample, descriptor, DDS_FREE_CONTENTS);
}

void* dds_zero_alloc(std::size_t bytes) {
  void* pointer = dds_alloc(bytes);  // dds_alloc returns zeroed memory
  if (pointer == nullptr) throw std::bad_alloc();
  return pointer;
}

void dds_release(void* pointer) noexcept { dds_free(pointer); }

}  // namespace cdpr::runtime::dds::detail
