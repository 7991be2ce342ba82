#include "fill.h"

#include <google/protobuf/descriptor.h>

#include <string>

namespace auvkit::msg::testing {
namespace gp = google::protobuf;

namespace {

void fill(gp::Message& msg, uint32_t seed, int depth);

void set_value(gp::Message& msg, const gp::FieldDescriptor* f, uint32_t v, int depth) {
  using FD = gp::FieldDescriptor;
  const auto* r = msg.GetReflection();
  const bool rep = f->is_repeated();
  const double d = v + 0.25 + f->number() / 1024.0;
  switch (f->cpp_type()) {
    case FD::CPPTYPE_INT32:
      rep ? r->AddInt32(&msg, f, -int32_t(v) - 1) : r->SetInt32(&msg, f, -int32_t(v) - 1);
      break;
    case FD::CPPTYPE_INT64:
      rep ? r->AddInt64(&msg, f, int64_t(v) * 1'000'003 + 7)
          : r->SetInt64(&msg, f, int64_t(v) * 1'000'003 + 7);
      break;
    case FD::CPPTYPE_UINT32:
      rep ? r->AddUInt32(&msg, f, v + 1) : r->SetUInt32(&msg, f, v + 1);
      break;
    case FD::CPPTYPE_UINT64: {
      // Above 2^53 so a reader that goes through doubles would lose it.
      const uint64_t u = (uint64_t{1} << 60) + v;
      rep ? r->AddUInt64(&msg, f, u) : r->SetUInt64(&msg, f, u);
      break;
    }
    case FD::CPPTYPE_DOUBLE:
      rep ? r->AddDouble(&msg, f, d) : r->SetDouble(&msg, f, d);
      break;
    case FD::CPPTYPE_FLOAT:
      rep ? r->AddFloat(&msg, f, float(d)) : r->SetFloat(&msg, f, float(d));
      break;
    case FD::CPPTYPE_BOOL:
      rep ? r->AddBool(&msg, f, true) : r->SetBool(&msg, f, true);
      break;
    case FD::CPPTYPE_ENUM: {
      const auto* e = f->enum_type();
      const auto* ev =
          e->value(e->value_count() - 1 - int(v % uint32_t(e->value_count() > 1 ? e->value_count() - 1 : 1)));
      rep ? r->AddEnumValue(&msg, f, ev->number()) : r->SetEnumValue(&msg, f, ev->number());
      break;
    }
    case FD::CPPTYPE_STRING: {
      std::string s;
      if (f->type() == FD::TYPE_BYTES) {
        for (uint32_t i = 0; i < 5 + v % 7; ++i) s += char((v * 31 + i * 7) & 0xff);
      } else {
        s = f->name() + "-" + std::to_string(v);
      }
      rep ? r->AddString(&msg, f, s) : r->SetString(&msg, f, s);
      break;
    }
    case FD::CPPTYPE_MESSAGE: {
      gp::Message* sub = rep ? r->AddMessage(&msg, f) : r->MutableMessage(&msg, f);
      fill(*sub, v, depth + 1);
      break;
    }
  }
}

void fill(gp::Message& msg, uint32_t seed, int depth) {
  const auto* d = msg.GetDescriptor();
  const auto* r = msg.GetReflection();
  if (d->full_name() == "google.protobuf.Timestamp" || d->full_name() == "google.protobuf.Duration") {
    r->SetInt64(&msg, d->FindFieldByNumber(1), 1'700'000'000 + seed);
    r->SetInt32(&msg, d->FindFieldByNumber(2), int32_t(seed * 1000 + 1));
    return;
  }
  if (depth > 6) return;  // no recursive schemas today; a guard should one appear
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    const uint32_t v = seed * 97 + uint32_t(f->number());
    set_value(msg, f, v, depth);
    if (f->is_repeated()) set_value(msg, f, v + 1, depth);
  }
}

}  // namespace

void fill_all_fields(gp::Message& msg, uint32_t seed) { fill(msg, seed, 0); }

}  // namespace auvkit::msg::testing
