// Status reporting of the .lodh codec: code names and the printf-style error builder.
// Messages are one line; the builders below never throw (formatting failures degrade to
// the bare code name) because Status crosses the exception-free public boundary.
#include <cstdio>

#include "internal.h"

namespace semisimp::format {

const char* status_code_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kTruncated: return "truncated";
    case StatusCode::kNotLodh: return "not a .lodh file";
    case StatusCode::kUnsupportedVersion: return "unsupported version";
    case StatusCode::kChecksumMismatch: return "checksum mismatch";
    case StatusCode::kMalformed: return "malformed";
    case StatusCode::kInvalidData: return "invalid data";
    case StatusCode::kLimitExceeded: return "limit exceeded";
    case StatusCode::kInvalidArgument: return "invalid argument";
  }
  return "unknown status";
}

std::string Status::to_string() const {
  if (ok()) return "ok";
  return std::string(status_code_name(code_)) + ": " + message_;
}

namespace detail {

Status make_error(StatusCode code, const char* fmt, ...) {
  char buffer[512];
  va_list args;
  va_start(args, fmt);
  int n = std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  if (n < 0) return Status(code, status_code_name(code));
  return Status(code, buffer);
}

Status with_context(const Status& status, const std::string& context) {
  if (status.ok()) return status;
  return Status(status.code(), context + ": " + status.message());
}

std::string type_name(uint32_t type) {
  std::string s(4, '?');
  for (int i = 0; i < 4; ++i) {
    char c = char((type >> (8 * i)) & 0xff);
    if (c >= 0x20 && c < 0x7f) s[size_t(i)] = c;
  }
  return s;
}

}  // namespace detail
}  // namespace semisimp::format
