#pragma once
// OwnedSample<T>: a topic sample that owns its strings and sequences and frees them (with
// dds_sample_free, DDS_FREE_CONTENTS) when destroyed. Zero-initialized, move-only. Reading into the
// same OwnedSample again reuses its buffers (Cyclone reallocates strings only when they grow).
//
// To fill a sample for writing use assign_string / allocate_sequence, which allocate with the
// DDS allocator so that the destructor can free them:
//
//   OwnedSample<cdpr_ServiceStatus> s;
//   assign_string(s->name, "control");

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <utility>

#include "cdpr/runtime/dds/topic_traits.hpp"

namespace cdpr::runtime::dds {

namespace detail {
void free_sample_contents(void* sample, const dds_topic_descriptor_t* descriptor) noexcept;
void* dds_zero_alloc(std::size_t bytes);  // zeroed, DDS allocator; throws std::bad_alloc
void dds_release(void* pointer) noexcept;
}  // namespace detail

template <TopicType T>
class OwnedSample {
 public:
  static_assert(std::is_trivially_copyable_v<T>, "idlc C structs are trivially copyable");

  OwnedSample() noexcept { std::memset(&value_, 0, sizeof value_); }
  ~OwnedSample() { detail::free_sample_contents(&value_, TopicTraits<T>::descriptor()); }

  OwnedSample(const OwnedSample&) = delete;
  OwnedSample& operator=(const OwnedSample&) = delete;
  OwnedSample(OwnedSample&& other) noexcept : OwnedSample() { swap(other); }
  OwnedSample& operator=(OwnedSample&& other) noexcept {
    if (this != &other) {
      OwnedSample moved(std::move(other));
      swap(moved);
    }
    return *this;
  }

  // Exchanges the contents (ownership of the heap members moves with the bytes).
  void swap(OwnedSample& other) noexcept {
    T tmp;
    std::memcpy(&tmp, &value_, sizeof(T));
    std::memcpy(&value_, &other.value_, sizeof(T));
    std::memcpy(&other.value_, &tmp, sizeof(T));
  }
  friend void swap(OwnedSample& a, OwnedSample& b) noexcept { a.swap(b); }

  [[nodiscard]] T& operator*() noexcept { return value_; }
  [[nodiscard]] const T& operator*() const noexcept { return value_; }
  [[nodiscard]] T* operator->() noexcept { return &value_; }
  [[nodiscard]] const T* operator->() const noexcept { return &value_; }
  [[nodiscard]] T* get() noexcept { return &value_; }
  [[nodiscard]] const T* get() const noexcept { return &value_; }

 private:
  T value_;
};

// Replaces the string `field` of an owned sample by a DDS-allocated copy of `value`.
inline void assign_string(char*& field, std::string_view value) {
  auto* copy = static_cast<char*>(detail::dds_zero_alloc(value.size() + 1));
  std::memcpy(copy, value.data(), value.size());
  detail::dds_release(field);
  field = copy;
}

// Gives an EMPTY sequence member of an owned sample `length` zeroed elements. Throws
// std::logic_error if the sequence already has a buffer (build samples once, then write them).
template <class Sequence>
auto& allocate_sequence(Sequence& sequence, std::uint32_t length) {
  using Element = std::remove_pointer_t<decltype(sequence._buffer)>;
  if (sequence._buffer != nullptr) {
    throw std::logic_error("allocate_sequence: the sequence already has a buffer");
  }
  sequence._buffer = static_cast<Element*>(detail::dds_zero_alloc(sizeof(Element) * length));
  sequence._maximum = length;
  sequence._length = length;
  sequence._release = true;
  return sequence;
}

// The text of a string member, "" for a null pointer.
[[nodiscard]] inline std::string_view view(const char* field) noexcept {
  return field != nullptr ? std::string_view(field) : std::string_view();
}

}  // namespace cdpr::runtime::dds
