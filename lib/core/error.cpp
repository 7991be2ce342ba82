#include "core/error.h"

namespace auvkit::core {
namespace {
std::string format_input_error(const std::string& file, std::optional<uint64_t> offset,
                               std::optional<uint64_t> record, const std::string& what) {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (offset) s += ": at byte " + std::to_string(*offset);
  if (record) s += (offset ? ", record " : ": record ") + std::to_string(*record);
  return s + ": " + what;
}
}  // namespace

InputError::InputError(std::string file, std::optional<uint64_t> offset, std::string what,
                       std::optional<uint64_t> record)
    : std::runtime_error(format_input_error(file, offset, record, what)),
      file_(std::move(file)),
      offset_(offset),
      record_(record),
      detail_(std::move(what)) {}

}  // namespace auvkit::core
