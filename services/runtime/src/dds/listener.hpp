#pragma once
// Internal: Cyclone listeners forwarding to ReaderCallbacks / WriterCallbacks.

#include <dds/dds.h>

#include <memory>

#include "cdpr/runtime/dds/reader_callbacks.hpp"
#include "cdpr/runtime/dds/writer_callbacks.hpp"

namespace cdpr::runtime::dds::detail {

struct ListenerDeleter {
  void operator()(dds_listener_t* listener) const noexcept { dds_delete_listener(listener); }
};
using ListenerPtr = std::unique_ptr<dds_listener_t, ListenerDeleter>;

// A listener calling the non-empty callbacks of `callbacks` (which must outlive the entity the
// listener is installed on). Null when every callback is empty.
[[nodiscard]] ListenerPtr make_reader_listener(const ReaderCallbacks* callbacks);
[[nodiscard]] ListenerPtr make_writer_listener(const WriterCallbacks* callbacks);

}  // namespace cdpr::runtime::dds::detail
