// Decodes any protobuf message of an .auv file from the schema embedded in the file, without generated
// code: JSON text for `auvlog export --json` and a flat "field path -> value" list for CSV.
//
// Flattening, chosen so that CSV columns stay put from one message to the next:
// - A scalar is one field named by its dotted path ("velocity_mps.x"). Enums print their value name.
//   Doubles and floats print the shortest text that reads back to the same value ("nan", "inf" too).
// - Every field of the schema is listed, set or not: an unset proto3 scalar prints its default; a field
//   with presence that is absent (proto3 `optional`, an unset sub-message, an unselected oneof member)
//   prints an empty value, and so do all fields below it.
// - google.protobuf.Timestamp and Duration become one integer field of nanoseconds at their path.
// - A repeated field with at most `max_repeated` elements is expanded element by element
//   ("beams[0].range_m", "beams[1].range_m", ...); a longer one is summarized by one field at its path
//   whose value is "<N items>", so a 256-beam multibeam ping does not make 2560 columns. Columns of a
//   repeated field therefore follow its length: exporters take the columns of a topic's first message.
// - A bytes field prints as base64 when at most `max_bytes` long, else as "<N bytes>".
#pragma once

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "log/records.h"

namespace auvkit::msg {

struct JsonOptions {
  // Print fields that hold their default value (proto3 omits them otherwise).
  bool include_defaults = true;
  bool pretty = false;
};

struct FlattenOptions {
  size_t max_repeated = 16;
  size_t max_bytes = 48;
};

struct FlatField {
  std::string path;
  std::string value;
  // A string, enum name, bytes or summary: CSV writers quote it.
  bool is_text = false;
};

class DynamicDecoder {
 public:
  DynamicDecoder();
  ~DynamicDecoder();
  DynamicDecoder(const DynamicDecoder&) = delete;
  DynamicDecoder& operator=(const DynamicDecoder&) = delete;

  // The message type of `schema`, loaded once per schema id from its FileDescriptorSet (a later schema
  // with the same id but other content replaces it). Throws core::InputError naming the schema when its
  // encoding is not "protobuf", its data is not a self-contained FileDescriptorSet or the name is not in it.
  const google::protobuf::Descriptor* type(const log::Schema& schema);

  // Parses `data`; throws core::InputError when the bytes do not parse as the schema's type.
  std::unique_ptr<google::protobuf::Message> decode(const log::Schema& schema,
                                                    std::span<const std::byte> data);

  // JSON in the proto3 mapping, with the .proto field names (not lowerCamelCase).
  std::string to_json(const log::Schema& schema, std::span<const std::byte> data,
                      const JsonOptions& options = {});

  // Replaces `out` with the flattened fields (see the file comment).
  void flatten(const log::Schema& schema, std::span<const std::byte> data, std::vector<FlatField>& out,
               const FlattenOptions& options = {});

 private:
  struct Entry {
    const log::Schema* source = nullptr;  // fast path: the same Schema object as last time
    std::string name;
    std::vector<std::byte> data;
    // Declared before the pool that reads from it, so it is destroyed after it.
    std::shared_ptr<void> database;
    std::unique_ptr<google::protobuf::DescriptorPool> pool;
    std::unique_ptr<google::protobuf::DynamicMessageFactory> factory;
    const google::protobuf::Descriptor* type = nullptr;
    std::unique_ptr<google::protobuf::Message> scratch;  // reused by to_json and flatten
  };
  Entry& entry(const log::Schema& schema);
  google::protobuf::Message& parse_scratch(Entry& e, const log::Schema& schema,
                                           std::span<const std::byte> data);

  std::map<uint16_t, Entry> entries_;
};

// Any message, flattened as DynamicDecoder::flatten does (usable with generated messages too).
void flatten_message(const google::protobuf::Message& msg, std::vector<FlatField>& out,
                     const FlattenOptions& options = {});

}  // namespace auvkit::msg
