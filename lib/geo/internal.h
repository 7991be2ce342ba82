// Helpers shared by the geo sources; not part of the public API.
#pragma once

#include <string>

#include "geo/geodetic.h"

namespace auvkit::geo::internal {

// Shortest decimal form that shows what the caller passed ("91.5", "nan").
std::string format_number(double x);

// Throws core::UsageError "geo: <context>: <what>".
[[noreturn]] void fail(const std::string& context, const std::string& what);

// Throws core::UsageError naming context when check(p) finds a problem.
void require_valid(const GeodeticPoint& p, const std::string& context);

}  // namespace auvkit::geo::internal
