// Schema data of the MCAP protobuf profile: a serialized google.protobuf.FileDescriptorSet.
#pragma once

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <cstddef>
#include <vector>

namespace auvkit::msg {

// The file that defines `type` and every file it depends on, transitively, each once and every file
// after its dependencies (what `protoc --include_imports --descriptor_set_out` writes), so a reader can
// load the set into an empty DescriptorPool in order. `type` must not be null.
google::protobuf::FileDescriptorSet file_descriptor_set_proto(const google::protobuf::Descriptor* type);

// The same, serialized: the `data` of the type's MCAP Schema record.
std::vector<std::byte> file_descriptor_set(const google::protobuf::Descriptor* type);

}  // namespace auvkit::msg
