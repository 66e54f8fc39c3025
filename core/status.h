// Status and Result<T>: expected failures (bad input, unusable data) as values.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace imucal {

// Why an operation failed: kInvalidInput: the data or options handed in are
// well-formed but wrong or unusable, and the message says where; kNotFound: a
// named thing does not exist; kConflict: the request contradicts the stored
// state; kUnavailable: storage (or another dependency) cannot be used now and a
// retry may succeed; kInternal: a fault of ours or of the environment, with a
// message for the operator's log; kMalformed: a request (a field, a document) that
// is not well-formed. Codes from kFirstFrontEndCode up belong to a front end, which
// names its own (http/edge_status.h: credentials, and what the HTTP edge refuses);
// core and the domain never make them.
enum class StatusCode : int {
  kOk,
  kInvalidInput,
  kNotFound,
  kConflict,
  kUnavailable,
  kInternal,
  kMalformed,
};
inline constexpr int kFirstFrontEndCode = 100;

class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidInput(std::string message) {
    return Status(StatusCode::kInvalidInput, std::move(message));
  }
  static Status NotFound(std::string message) {
    return Status(StatusCode::kNotFound, std::move(message));
  }
  static Status Conflict(std::string message) {
    return Status(StatusCode::kConflict, std::move(message));
  }
  static Status Unavailable(std::string message) {
    return Status(StatusCode::kUnavailable, std::move(message));
  }
  static Status Internal(std::string message) {
    return Status(StatusCode::kInternal, std::move(message));
  }
  static Status Malformed(std::string message) {
    return Status(StatusCode::kMalformed, std::move(message));
  }
  // Any code, for a front end's own (the HTTP edge's, credentials).
  static Status Of(StatusCode code, std::string message) {
    assert(code != StatusCode::kOk);
    return Status(code, std::move(message));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Returns a copy whose message starts with `context`: "context: message".
  Status WithContext(const std::string& context) const {
    Status s(code_, context + ": " + message_);
    s.pointer_ = pointer_;
    return s;
  }

  // The field of a request at fault, as a JSON Pointer (RFC 6901) into the
  // request's fields ("/height_m", "/positions/2/accel"; tokens escaped by
  // PointerToken); "" when no one field is. A front end names it beside the
  // message (http/problem.cc: `errors`).
  Status At(std::string pointer) && {
    pointer_ = std::move(pointer);
    return std::move(*this);
  }
  const std::string& pointer() const { return pointer_; }

 private:
  Status(StatusCode code, std::string message)
      : code_(code), message_(std::move(message)) {}

  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string pointer_;
};

// "/" and the token of a JSON Pointer for `name` (RFC 6901 §4: '~' as "~0", '/' as
// "~1"), so that a field name a client sent can be pointed at.
inline std::string PointerToken(std::string_view name) {
  std::string t(1, '/');
  for (char c : name) {
    if (c == '~') {
      t += "~0";
    } else if (c == '/') {
      t += "~1";
    } else {
      t += c;
    }
  }
  return t;
}

// A value or the Status saying why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    assert(!status_.ok() && "a Result without a value needs an error status");
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }

  T& value() & { assert(ok()); return *value_; }
  const T& value() const& { assert(ok()); return *value_; }
  T&& value() && { assert(ok()); return std::move(*value_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace imucal
