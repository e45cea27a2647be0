#pragma once
/// @file RequestHead.hpp
/// The daemon's own reading of an HTTP/1.1 request head, before cpp-httplib sees the request:
/// strict framing (one Content-Length, or chunked and nothing else), a target whose path and
/// query decode to valid UTF-8, and the facts the connection's policy needs (Host, Origin,
/// Authorization, Content-Type) so that a request can be refused before its body is read.
/// Pure functions over bytes: the socket side is HttpServer.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace poreflow::api {

/// A request refused by the front: its status, a message naming what is wrong, and the field.
struct Refusal {
  int status = 0;
  std::string message;
  std::string field;
};

struct RequestHead {
  std::string method, target, version;
  std::vector<std::pair<std::string, std::string>> headers;  ///< as sent, names kept
  std::optional<std::size_t> content_length;
  bool chunked = false;
  bool expect_continue = false;
  bool wants_close = false;  ///< Connection: close, or HTTP/1.0 without keep-alive

  /// The value of a header (names compare without case); nullopt when absent.
  std::optional<std::string> header(std::string_view name) const;
  bool isMutation() const { return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE"; }
  /// The head as cpp-httplib will read it: the request line and headers without framing or
  /// Expect, then Content-Length: body_bytes (always for a mutation: no body is an empty body).
  std::string normalized(std::size_t body_bytes) const;
};

/// Parses a head (the bytes up to and without the blank line). Throws nothing; on a refusal
/// returns it in `refusal` (400, 501 for an unknown Transfer-Encoding, 505, 415 for a
/// Content-Encoding, 413 for a Content-Length over `max_body_bytes`).
std::optional<RequestHead> parseRequestHead(std::string_view head, std::size_t max_body_bytes, Refusal& refusal);

/// `s` with A-Z lowered (header names, media types and host names compare without case).
std::string asciiLower(std::string_view s);

/// Equal strings, in a time that does not depend on where they differ (tokens).
bool constantTimeEqual(const std::string& a, const std::string& b);

/// Whether the bytes are well-formed UTF-8 (no overlongs, no surrogates, nothing above U+10FFFF).
bool isValidUtf8(std::string_view bytes);

/// Percent-decodes `text` ('+' is kept as is); nullopt when an escape is malformed.
std::optional<std::string> percentDecode(std::string_view text);

/// Checks that the target's path and every query key and value decode to UTF-8 without
/// control characters; the refusal names "path" or the parameter.
std::optional<Refusal> checkTarget(std::string_view target);

/// The chunked body decoder: feed it bytes, it appends the data to `body` and says when the
/// last chunk and the trailers have been read; a body over max_bytes is a 413.
class ChunkedDecoder {
 public:
  explicit ChunkedDecoder(std::size_t max_bytes) : m_max(max_bytes) {}
  /// Consumes what it can of `in` (erasing it from the front); true when the body is complete
  /// (what remains in `in` belongs to the next request). Sets `refusal` on malformed framing.
  bool feed(std::string& in, std::string& body, Refusal& refusal);

 private:
  enum class Part { Size, Data, DataEnd, Trailer } m_part = Part::Size;
  std::size_t m_max, m_left = 0;
};

}  // namespace poreflow::api
