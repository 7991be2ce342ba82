#include "msg/descriptor_set.h"

#include <cassert>
#include <string>
#include <unordered_set>

namespace auvkit::msg {
namespace {

// Post-order walk: dependencies are appended before the file that imports them.
void add_file(const google::protobuf::FileDescriptor* file, std::unordered_set<std::string>& seen,
              google::protobuf::FileDescriptorSet& set) {
  if (!seen.insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) add_file(file->dependency(i), seen, set);
  file->CopyTo(set.add_file());
}

}  // namespace

google::protobuf::FileDescriptorSet file_descriptor_set_proto(const google::protobuf::Descriptor* type) {
  assert(type != nullptr);
  google::protobuf::FileDescriptorSet set;
  std::unordered_set<std::string> seen;
  add_file(type->file(), seen, set);
  return set;
}

std::vector<std::byte> file_descriptor_set(const google::protobuf::Descriptor* type) {
  const auto set = file_descriptor_set_proto(type);
  std::vector<std::byte> bytes(set.ByteSizeLong());
  set.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(bytes.data()));
  return bytes;
}

}  // namespace auvkit::msg
