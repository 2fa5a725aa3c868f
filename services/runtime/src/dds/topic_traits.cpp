#include "cdpr/runtime/dds/topic_traits.hpp"

#include <dds/dds.h>
#include <dds/ddsc/dds_opcodes.h>

#include <cstddef>
#include <optional>

namespace cdpr::runtime::dds {
namespace {

bool is_primitive(uint32_t code) noexcept {
  return code == DDS_OP_VAL_1BY || code == DDS_OP_VAL_2BY || code == DDS_OP_VAL_4BY ||
         code == DDS_OP_VAL_8BY || code == DDS_OP_VAL_BLN;
}

// Words taken by one ADR instruction (opcode word included) for the member kinds idlc emits for
// the types of idl/dds; nullopt for a kind not handled here.
std::optional<std::size_t> adr_length(uint32_t op) noexcept {
  const uint32_t type = DDS_OP_TYPE(op);
  const uint32_t subtype = DDS_OP_SUBTYPE(op);
  if (is_primitive(type) || type == DDS_OP_VAL_STR) return 2;
  if (type == DDS_OP_VAL_ENU || type == DDS_OP_VAL_BST || type == DDS_OP_VAL_EXT) return 3;
  if (type == DDS_OP_VAL_ARR) {
    if (is_primitive(subtype) || subtype == DDS_OP_VAL_STR) return 3;
    if (subtype == DDS_OP_VAL_ENU) return 4;
    if (subtype == DDS_OP_VAL_STU) return 5;
    return std::nullopt;
  }
  if (type == DDS_OP_VAL_SEQ || type == DDS_OP_VAL_BSQ) {
    const std::size_t bound = type == DDS_OP_VAL_BSQ ? 1 : 0;
    if (is_primitive(subtype) || subtype == DDS_OP_VAL_STR) return 2 + bound;
    if (subtype == DDS_OP_VAL_ENU) return 3 + bound;
    if (subtype == DDS_OP_VAL_STU) return 4 + bound;
    return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

// Walks the m_nops instructions of the serialization program. Unknown instructions make the
// answer "true" (conservative: the type is then treated as owning heap memory).
bool descriptor_has_heap_members(const dds_topic_descriptor_t& descriptor) noexcept {
  if ((descriptor.m_flagset & DDS_TOPIC_FIXED_SIZE) != 0) return false;
  const uint32_t* ops = descriptor.m_ops;
  std::size_t word = 0;
  for (uint32_t instruction = 0; instruction < descriptor.m_nops; ++instruction) {
    const uint32_t op = ops[word];
    switch (DDS_OP(op)) {
      case DDS_OP_RTS:
      case DDS_OP_DLC:
      case DDS_OP_PLC:
        word += 1;
        break;
      case DDS_OP_ADR: {
        if ((op & DDS_OP_FLAG_EXT) != 0) return true;
        const uint32_t type = DDS_OP_TYPE(op);
        if (type == DDS_OP_VAL_STR || type == DDS_OP_VAL_SEQ || type == DDS_OP_VAL_BSQ) return true;
        if (type == DDS_OP_VAL_ARR && DDS_OP_SUBTYPE(op) == DDS_OP_VAL_STR) return true;
        const auto length = adr_length(op);
        if (!length) return true;
        word += *length;
        break;
      }
      default:
        return true;
    }
  }
  return false;
}

}  // namespace cdpr::runtime::dds
