// What an .auv file may hold: every schema auvkit defines or uses, and the topic naming conventions
// (DESIGN.md, docs/format.md) with the schema each topic carries.
#pragma once

#include <google/protobuf/descriptor.h>

#include <span>
#include <string_view>

namespace auvkit::msg {

// Every top-level message type of proto/auvkit and proto/foxglove, sorted by full name. Referencing
// them here also links all generated descriptors into any program that uses the catalog.
std::span<const google::protobuf::Descriptor* const> all_schemas();

// The type of that full name ("auvkit.SidescanPing"), or null.
const google::protobuf::Descriptor* find_schema(std::string_view full_name);

struct TopicConvention {
  // "<name>" stands for one path segment, "<topic>" for one or more.
  std::string_view pattern;
  std::string_view schema;
  std::string_view description;
};

// In the order docs/format.md lists them.
std::span<const TopicConvention> topic_conventions();

// The convention `topic` follows (the first matching pattern), or null for a topic of no convention.
const TopicConvention* find_topic_convention(std::string_view topic);

}  // namespace auvkit::msg
