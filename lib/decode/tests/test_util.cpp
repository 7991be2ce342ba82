#include "decode/tests/test_util.h"

#include <algorithm>
#include <cstring>

#include "core/options.h"

namespace auvkit::decode::test {

std::vector<std::byte> bytes(std::string_view text) {
  std::vector<std::byte> v(text.size());
  std::memcpy(v.data(), text.data(), text.size());
  return v;
}

std::string text(std::span<const std::byte> b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

std::vector<std::byte> file_bytes(const std::filesystem::path& path) {
  return core::read_file(path.string());
}

ShortReadSource::ShortReadSource(std::span<const std::byte> bytes, size_t max_read, unsigned seed)
    : bytes_(bytes), max_(std::max<size_t>(1, max_read)), state_(seed) {}

size_t ShortReadSource::read(void* data, size_t size) {
  state_ = state_ * 1103515245u + 12345u;
  const size_t want = std::min({size, 1 + (state_ >> 8) % max_, bytes_.size() - static_cast<size_t>(pos_)});
  std::memcpy(data, bytes_.data() + pos_, want);
  pos_ += want;
  return want;
}

std::unique_ptr<Decoded> decode(std::string_view id, std::span<const std::byte> input,
                                const DecodeOptions& options) {
  const DecoderInfo* info = registry().find(id);
  if (!info) throw std::logic_error("no decoder " + std::string(id));
  auto out = std::make_unique<Decoded>();
  core::OptionValues values(registry().options());
  for (const auto& s : options.sets) values.set_assignment(s, core::OptionSource::kSet);
  DecodeContext ctx;
  ctx.file = "<test>";
  ctx.options = &values;
  ctx.summary = &out->summary;
  Decoded* d = out.get();
  ctx.warn = [d](const std::string& w) { d->warnings.push_back(w); };
  ctx.on_sensor = [d](const msg::SensorMounting& m) { d->sensors.push_back(m); };
  std::unique_ptr<core::ByteSource> source;
  if (options.max_read > 0)
    source = std::make_unique<ShortReadSource>(input, options.max_read);
  else
    source = std::make_unique<core::MemorySource>(input, "<test>", options.seekable);
  auto decoder = info->create(*source, ctx);
  while (decoder->decode_next(out->sink)) {
  }
  out->stats = decoder->stats();
  return out;
}

std::unique_ptr<Decoded> decode(std::string_view id, std::string_view text, const DecodeOptions& options) {
  const auto b = bytes(text);
  return decode(id, std::span<const std::byte>(b), options);
}

bool same_message(const HeldMessage& a, const HeldMessage& b) {
  return a.topic == b.topic && a.log_time_ns == b.log_time_ns &&
         a.message->GetDescriptor() == b.message->GetDescriptor() &&
         a.message->SerializeAsString() == b.message->SerializeAsString();
}

bool same_messages(const std::deque<HeldMessage>& a, const std::deque<HeldMessage>& b, std::string* why) {
  if (a.size() != b.size()) {
    if (why) *why = "counts differ: " + std::to_string(a.size()) + " vs " + std::to_string(b.size());
    return false;
  }
  for (size_t i = 0; i < a.size(); ++i) {
    if (!same_message(a[i], b[i])) {
      if (why) *why = "message " + std::to_string(i) + " differs (" + a[i].topic + " vs " + b[i].topic + ")";
      return false;
    }
  }
  return true;
}

}  // namespace auvkit::decode::test
