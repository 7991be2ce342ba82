#include "log/records.h"

#include <cstdio>

#include "core/error.h"

namespace auvkit::log {
namespace {
constexpr std::string_view kRecordNames[] = {"",           "Header",        "Footer",          "Schema",
                                             "Channel",    "Message",       "Chunk",           "MessageIndex",
                                             "ChunkIndex", "Attachment",    "AttachmentIndex", "Statistics",
                                             "Metadata",   "MetadataIndex", "SummaryOffset",   "DataEnd"};
}  // namespace

std::string opcode_name(uint8_t opcode) {
  if (is_known_opcode(opcode)) return std::string(kRecordNames[opcode]);
  char text[24];
  std::snprintf(text, sizeof text, "opcode 0x%02X", static_cast<unsigned>(opcode));
  return text;
}

std::string_view compression_name(Compression compression) {
  switch (compression) {
    case Compression::kNone:
      return "";
    case Compression::kLz4:
      return "lz4";
    case Compression::kZstd:
      return "zstd";
  }
  return "";
}

Compression parse_compression(std::string_view name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "lz4") return Compression::kLz4;
  if (name == "zstd") return Compression::kZstd;
  throw core::UsageError("compression = '" + std::string(name) + "', must be one of none, lz4, zstd");
}

std::string_view record_type_name(const Record& record) {
  return std::visit(
      [](const auto& r) -> std::string_view {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, Header>) return "Header";
        if constexpr (std::is_same_v<T, Footer>) return "Footer";
        if constexpr (std::is_same_v<T, Schema>) return "Schema";
        if constexpr (std::is_same_v<T, Channel>) return "Channel";
        if constexpr (std::is_same_v<T, Message>) return "Message";
        if constexpr (std::is_same_v<T, Chunk>) return "Chunk";
        if constexpr (std::is_same_v<T, MessageIndex>) return "MessageIndex";
        if constexpr (std::is_same_v<T, ChunkIndex>) return "ChunkIndex";
        if constexpr (std::is_same_v<T, Attachment>) return "Attachment";
        if constexpr (std::is_same_v<T, AttachmentIndex>) return "AttachmentIndex";
        if constexpr (std::is_same_v<T, Statistics>) return "Statistics";
        if constexpr (std::is_same_v<T, Metadata>) return "Metadata";
        if constexpr (std::is_same_v<T, MetadataIndex>) return "MetadataIndex";
        if constexpr (std::is_same_v<T, SummaryOffset>) return "SummaryOffset";
        if constexpr (std::is_same_v<T, DataEnd>) return "DataEnd";
        if constexpr (std::is_same_v<T, UnknownRecord>) return "Unknown";
      },
      record);
}

std::string to_string(const Damage& damage) {
  return "at byte " + std::to_string(damage.offset) + ": " + damage.what;
}

}  // namespace auvkit::log
