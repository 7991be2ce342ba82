#include "msg/dynamic_decoder.h"

#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/descriptor_database.h>
#include <google/protobuf/util/json_util.h>

#include <charconv>
#include <cstring>

#include "core/error.h"
#include "msg/proto_io.h"

namespace auvkit::msg {
namespace gp = google::protobuf;

namespace {

std::string schema_label(const log::Schema& schema) {
  return "schema " + std::to_string(schema.id) + " (" + schema.name + ")";
}

// Collects the pool's complaints so the error says which file or type was wrong.
class ErrorCollector final : public gp::DescriptorPool::ErrorCollector {
 public:
  void AddError(const std::string& filename, const std::string& element, const gp::Message*, ErrorLocation,
                const std::string& message) override {
    if (!text.empty()) text += "; ";
    text += filename + ": " + (element.empty() ? "" : element + ": ") + message;
  }
  std::string text;
};

void base64(std::span<const std::byte> in, std::string& out) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  size_t i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const uint32_t v = (uint32_t(in[i]) << 16) | (uint32_t(in[i + 1]) << 8) | uint32_t(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (const size_t rest = in.size() - i; rest > 0) {
    uint32_t v = uint32_t(in[i]) << 16;
    if (rest == 2) v |= uint32_t(in[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
}

template <class T>
std::string number(T v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool is_time_type(const gp::Descriptor* d) {
  return d->full_name() == "google.protobuf.Timestamp" || d->full_name() == "google.protobuf.Duration";
}

class Flattener {
 public:
  Flattener(std::vector<FlatField>& out, const FlattenOptions& options) : out_(out), options_(options) {}

  // `msg` null: an absent sub-message; its fields print empty values.
  void message(const gp::Message* msg, const gp::Descriptor* d) {
    for (int i = 0; i < d->field_count(); ++i) field(msg, d->field(i));
  }

 private:
  void field(const gp::Message* msg, const gp::FieldDescriptor* f) {
    const size_t mark = path_.size();
    if (!path_.empty()) path_ += '.';
    path_ += f->name();
    if (f->is_repeated()) {
      const int n = msg ? msg->GetReflection()->FieldSize(*msg, f) : 0;
      if (static_cast<size_t>(n) > options_.max_repeated) {
        emit("<" + std::to_string(n) + " items>", true);
      } else {
        const size_t element_mark = path_.size();
        for (int k = 0; k < n; ++k) {
          path_ += '[';
          path_ += std::to_string(k);
          path_ += ']';
          value(msg, f, k);
          path_.resize(element_mark);
        }
      }
    } else {
      const bool present = msg && (!f->has_presence() || msg->GetReflection()->HasField(*msg, f));
      value(present ? msg : nullptr, f, -1);
    }
    path_.resize(mark);
  }

  // One value of `f` in `msg` (element `index` of a repeated field, or the singular value for -1).
  void value(const gp::Message* msg, const gp::FieldDescriptor* f, int index) {
    using FD = gp::FieldDescriptor;
    if (f->cpp_type() == FD::CPPTYPE_MESSAGE) {
      const gp::Message* sub = nullptr;
      if (msg) {
        const auto* r = msg->GetReflection();
        sub = index < 0 ? &r->GetMessage(*msg, f) : &r->GetRepeatedMessage(*msg, f, index);
      }
      if (is_time_type(f->message_type())) {
        time_value(sub);
      } else {
        message(sub, f->message_type());
      }
      return;
    }
    if (!msg) return emit("", false);
    const auto* r = msg->GetReflection();
    const bool rep = index >= 0;
    switch (f->cpp_type()) {
      case FD::CPPTYPE_INT32:
        return emit(number(rep ? r->GetRepeatedInt32(*msg, f, index) : r->GetInt32(*msg, f)), false);
      case FD::CPPTYPE_INT64:
        return emit(number(rep ? r->GetRepeatedInt64(*msg, f, index) : r->GetInt64(*msg, f)), false);
      case FD::CPPTYPE_UINT32:
        return emit(number(rep ? r->GetRepeatedUInt32(*msg, f, index) : r->GetUInt32(*msg, f)), false);
      case FD::CPPTYPE_UINT64:
        return emit(number(rep ? r->GetRepeatedUInt64(*msg, f, index) : r->GetUInt64(*msg, f)), false);
      case FD::CPPTYPE_DOUBLE:
        return emit(number(rep ? r->GetRepeatedDouble(*msg, f, index) : r->GetDouble(*msg, f)), false);
      case FD::CPPTYPE_FLOAT:
        return emit(number(rep ? r->GetRepeatedFloat(*msg, f, index) : r->GetFloat(*msg, f)), false);
      case FD::CPPTYPE_BOOL:
        return emit((rep ? r->GetRepeatedBool(*msg, f, index) : r->GetBool(*msg, f)) ? "true" : "false",
                    false);
      case FD::CPPTYPE_ENUM: {
        const int v = rep ? r->GetRepeatedEnumValue(*msg, f, index) : r->GetEnumValue(*msg, f);
        const auto* ev = f->enum_type()->FindValueByNumber(v);
        return emit(ev ? ev->name() : number(v), ev != nullptr);
      }
      case FD::CPPTYPE_STRING: {
        std::string scratch;
        const std::string& s = rep ? r->GetRepeatedStringReference(*msg, f, index, &scratch)
                                   : r->GetStringReference(*msg, f, &scratch);
        if (f->type() != FD::TYPE_BYTES) return emit(s, true);
        if (s.size() > options_.max_bytes) return emit("<" + std::to_string(s.size()) + " bytes>", true);
        std::string text;
        base64(std::as_bytes(std::span(s.data(), s.size())), text);
        return emit(std::move(text), true);
      }
      case FD::CPPTYPE_MESSAGE:
        break;  // handled above
    }
  }

  // Timestamp and Duration (seconds = field 1, nanos = field 2) as one count of nanoseconds.
  void time_value(const gp::Message* t) {
    if (!t) return emit("", false);
    const auto* d = t->GetDescriptor();
    const auto* r = t->GetReflection();
    const int64_t seconds = r->GetInt64(*t, d->FindFieldByNumber(1));
    const int32_t nanos = r->GetInt32(*t, d->FindFieldByNumber(2));
    emit(number(seconds * 1'000'000'000 + nanos), false);
  }

  void emit(std::string value, bool is_text) { out_.push_back({path_, std::move(value), is_text}); }

  std::vector<FlatField>& out_;
  const FlattenOptions& options_;
  std::string path_;
};

}  // namespace

DynamicDecoder::DynamicDecoder() = default;
DynamicDecoder::~DynamicDecoder() = default;

DynamicDecoder::Entry& DynamicDecoder::entry(const log::Schema& schema) {
  if (auto it = entries_.find(schema.id); it != entries_.end()) {
    Entry& e = it->second;
    if (e.source == &schema && e.name == schema.name && e.data.size() == schema.data.size()) return e;
    if (e.name == schema.name && e.data == schema.data) {
      e.source = &schema;
      return e;
    }
    entries_.erase(it);
  }
  if (schema.encoding != kProtobufEncoding) {
    throw core::InputError(schema_label(schema), std::nullopt,
                           "schema encoding is \"" + schema.encoding + "\", not \"protobuf\"");
  }
  gp::FileDescriptorSet set;
  if (!set.ParseFromArray(schema.data.data(), static_cast<int>(schema.data.size()))) {
    throw core::InputError(schema_label(schema), std::nullopt, "schema data is not a FileDescriptorSet");
  }
  // The pool pulls files from the set in any order; a file the set lacks (a writer that left out
  // google/protobuf/timestamp.proto, say) falls back to the compiled-in descriptors.
  struct Database {
    gp::SimpleDescriptorDatabase own;
    gp::DescriptorPoolDatabase builtin{*gp::DescriptorPool::generated_pool()};
    gp::MergedDescriptorDatabase merged{&own, &builtin};
  };
  auto db = std::make_shared<Database>();
  for (const auto& file : set.file()) {
    if (!db->own.Add(file)) {
      throw core::InputError(schema_label(schema), std::nullopt,
                             "schema data holds " + file.name() + " twice");
    }
  }
  ErrorCollector errors;
  Entry e;
  e.pool = std::make_unique<gp::DescriptorPool>(&db->merged, &errors);
  e.type = e.pool->FindMessageTypeByName(schema.name);
  if (!e.type) {
    throw core::InputError(schema_label(schema), std::nullopt,
                           "message type not found in the schema's FileDescriptorSet" +
                               (errors.text.empty() ? "" : ": " + errors.text));
  }
  e.database = std::move(db);
  e.factory = std::make_unique<gp::DynamicMessageFactory>(e.pool.get());
  e.scratch.reset(e.factory->GetPrototype(e.type)->New());
  e.source = &schema;
  e.name = schema.name;
  e.data = schema.data;
  return entries_.insert_or_assign(schema.id, std::move(e)).first->second;
}

const gp::Descriptor* DynamicDecoder::type(const log::Schema& schema) { return entry(schema).type; }

gp::Message& DynamicDecoder::parse_scratch(Entry& e, const log::Schema& schema,
                                           std::span<const std::byte> data) {
  if (!e.scratch->ParseFromArray(data.data(), static_cast<int>(data.size()))) {
    throw core::InputError(schema_label(schema), std::nullopt,
                           "message of " + std::to_string(data.size()) + " bytes does not parse");
  }
  return *e.scratch;
}

std::unique_ptr<gp::Message> DynamicDecoder::decode(const log::Schema& schema,
                                                    std::span<const std::byte> data) {
  Entry& e = entry(schema);
  std::unique_ptr<gp::Message> msg(e.factory->GetPrototype(e.type)->New());
  if (!msg->ParseFromArray(data.data(), static_cast<int>(data.size()))) {
    throw core::InputError(schema_label(schema), std::nullopt,
                           "message of " + std::to_string(data.size()) + " bytes does not parse");
  }
  return msg;
}

std::string DynamicDecoder::to_json(const log::Schema& schema, std::span<const std::byte> data,
                                    const JsonOptions& options) {
  const gp::Message& msg = parse_scratch(entry(schema), schema, data);
  gp::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  print.always_print_primitive_fields = options.include_defaults;
  print.add_whitespace = options.pretty;
  std::string json;
  if (auto status = gp::util::MessageToJsonString(msg, &json, print); !status.ok()) {
    throw core::InputError(schema_label(schema), std::nullopt, "cannot print as JSON: " + status.ToString());
  }
  return json;
}

void DynamicDecoder::flatten(const log::Schema& schema, std::span<const std::byte> data,
                             std::vector<FlatField>& out, const FlattenOptions& options) {
  flatten_message(parse_scratch(entry(schema), schema, data), out, options);
}

void flatten_message(const gp::Message& msg, std::vector<FlatField>& out, const FlattenOptions& options) {
  out.clear();
  Flattener(out, options).message(&msg, msg.GetDescriptor());
}

}  // namespace auvkit::msg
