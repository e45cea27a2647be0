#include "orchestrator/api/RequestHead.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>

namespace poreflow::api {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool isTokenChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) ||
         std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

/// Printable ASCII or UTF-8 continuation bytes in a header value, tab allowed; no NUL, CR, LF.
bool isFieldValue(std::string_view v) {
  return std::all_of(v.begin(), v.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u == '\t' || (u >= 0x20 && u != 0x7f);
  });
}

/// A short, printable quote of client bytes for an error message.
std::string quote(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 60)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? std::string(1, c)
                                   : "\\x" + std::string("0123456789abcdef").substr(u >> 4, 1) +
                                         std::string("0123456789abcdef").substr(u & 15, 1);
  }
  return out;
}

bool refuse(Refusal& r, int status, std::string message, std::string field = "") {
  r = {status, std::move(message), std::move(field)};
  return false;
}

bool applyHeader(RequestHead& h, const std::string& name, std::string_view value, std::size_t max_body, Refusal& r) {
  if (name == "content-length") {
    std::size_t n = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
    if (value.empty() || ec != std::errc() || end != value.data() + value.size())
      return refuse(r, 400, "Content-Length: must be a decimal number of bytes (got \"" + quote(value) + "\")",
                    "Content-Length");
    if (h.content_length && *h.content_length != n)
      return refuse(r, 400, "Content-Length: given twice with different values", "Content-Length");
    if (n > max_body)
      return refuse(r, 413, "the request body is larger than " + std::to_string(max_body) + " bytes", "Content-Length");
    h.content_length = n;
  } else if (name == "transfer-encoding") {
    if (asciiLower(value) != "chunked" || h.chunked)
      return refuse(r, 501, "Transfer-Encoding: only chunked is accepted (got \"" + quote(value) + "\")",
                    "Transfer-Encoding");
    h.chunked = true;
  } else if (name == "content-encoding") {
    if (asciiLower(value) != "identity")
      return refuse(r, 415, "Content-Encoding: bodies are accepted uncompressed only (got \"" + quote(value) + "\")",
                    "Content-Encoding");
  } else if (name == "expect") {
    if (asciiLower(value) != "100-continue")
      return refuse(r, 417, "Expect: only 100-continue is understood (got \"" + quote(value) + "\")", "Expect");
    h.expect_continue = true;
  } else if (name == "connection") {
    const std::string v = asciiLower(value);
    if (v.find("close") != std::string::npos) h.wants_close = true;
    if (v.find("keep-alive") != std::string::npos && h.version == "HTTP/1.0") h.wants_close = false;
  } else if (name == "host" && h.header("Host")) {
    return refuse(r, 400, "Host: given twice", "Host");
  }
  return true;
}

bool parseRequestLine(std::string_view line, RequestHead& h, Refusal& r) {
  const auto sp1 = line.find(' ');
  const auto sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || line.find(' ', sp2 + 1) != std::string_view::npos)
    return refuse(r, 400, "the request line is not METHOD TARGET HTTP/1.1 (got \"" + quote(line) + "\")");
  h.method = std::string(line.substr(0, sp1));
  h.target = std::string(line.substr(sp1 + 1, sp2 - sp1 - 1));
  h.version = std::string(line.substr(sp2 + 1));
  if (h.method.empty() || !std::all_of(h.method.begin(), h.method.end(), isTokenChar))
    return refuse(r, 400, "the method is not a token (got \"" + quote(h.method) + "\")");
  if (h.version != "HTTP/1.1" && h.version != "HTTP/1.0")
    return refuse(r, 505, "only HTTP/1.1 and HTTP/1.0 are served (got \"" + quote(h.version) + "\")");
  if (h.target.empty() || h.target[0] != '/')
    return refuse(r, 400, "the target must be a path starting with / (got \"" + quote(h.target) + "\")", "path");
  h.wants_close = h.version == "HTTP/1.0";
  return true;
}

}  // namespace

std::string asciiLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool constantTimeEqual(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t k = 0; k < std::max(a.size(), b.size()); ++k)
    diff |= static_cast<unsigned char>((k < a.size() ? a[k] : 0) ^ (k < b.size() ? b[k] : 0));
  return diff == 0;
}

std::optional<std::string> RequestHead::header(std::string_view name) const {
  const std::string want = asciiLower(name);
  for (const auto& [k, v] : headers)
    if (asciiLower(k) == want) return v;
  return std::nullopt;
}

std::string RequestHead::normalized(std::size_t body_bytes) const {
  std::string out = method + " " + target + " " + version + "\r\n";
  for (const auto& [k, v] : headers) {
    const std::string n = asciiLower(k);
    if (n == "content-length" || n == "transfer-encoding" || n == "expect" || n == "content-encoding") continue;
    out += k + ": " + v + "\r\n";
  }
  if (isMutation() || body_bytes > 0) out += "Content-Length: " + std::to_string(body_bytes) + "\r\n";
  return out + "\r\n";
}

std::optional<RequestHead> parseRequestHead(std::string_view head, std::size_t max_body, Refusal& refusal) {
  RequestHead h;
  std::size_t pos = head.find("\r\n");
  if (!parseRequestLine(head.substr(0, pos), h, refusal)) return std::nullopt;
  while (pos != std::string_view::npos) {
    const std::size_t start = pos + 2;
    pos = head.find("\r\n", start);
    const std::string_view line =
        head.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start);
    if (line.empty()) continue;
    const auto colon = line.find(':');
    if (line[0] == ' ' || line[0] == '\t') {
      refuse(refusal, 400, "a header continues on a folded line (obsolete line folding is refused)");
      return std::nullopt;
    }
    const std::string_view name = colon == std::string_view::npos ? line : line.substr(0, colon);
    if (colon == std::string_view::npos || name.empty() || !std::all_of(name.begin(), name.end(), isTokenChar)) {
      refuse(refusal, 400, "a header line is not NAME: VALUE (got \"" + quote(line) + "\")");
      return std::nullopt;
    }
    const std::string_view value = trim(line.substr(colon + 1));
    if (!isFieldValue(value)) {
      refuse(refusal, 400, std::string(name) + ": the value holds a control character", std::string(name));
      return std::nullopt;
    }
    if (!applyHeader(h, asciiLower(name), value, max_body, refusal)) return std::nullopt;
    h.headers.emplace_back(std::string(name), std::string(value));
  }
  if (h.chunked && h.content_length) {
    refuse(refusal, 400, "Content-Length and Transfer-Encoding: chunked together are refused", "Transfer-Encoding");
    return std::nullopt;
  }
  if (h.version == "HTTP/1.1" && !h.header("Host")) {
    refuse(refusal, 400, "Host: required in HTTP/1.1", "Host");
    return std::nullopt;
  }
  return h;
}

bool isValidUtf8(std::string_view s) {
  for (std::size_t k = 0; k < s.size();) {
    const auto c = static_cast<unsigned char>(s[k]);
    if (c < 0x80) {
      ++k;
      continue;
    }
    int n = 0;
    std::uint32_t cp = 0;
    if ((c & 0xe0) == 0xc0) n = 1, cp = c & 0x1f;
    else if ((c & 0xf0) == 0xe0) n = 2, cp = c & 0x0f;
    else if ((c & 0xf8) == 0xf0) n = 3, cp = c & 0x07;
    else return false;
    if (k + static_cast<std::size_t>(n) >= s.size()) return false;
    for (int j = 1; j <= n; ++j) {
      const auto d = static_cast<unsigned char>(s[k + static_cast<std::size_t>(j)]);
      if ((d & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3f);
    }
    static constexpr std::uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    k += static_cast<std::size_t>(n) + 1;
  }
  return true;
}

std::optional<std::string> percentDecode(std::string_view text) {
  std::string out;
  for (std::size_t k = 0; k < text.size(); ++k) {
    if (text[k] != '%') {
      out += text[k];
      continue;
    }
    if (k + 2 >= text.size()) return std::nullopt;
    unsigned value = 0;
    const auto [end, ec] = std::from_chars(text.data() + k + 1, text.data() + k + 3, value, 16);
    if (ec != std::errc() || end != text.data() + k + 3) return std::nullopt;
    out += static_cast<char>(value);
    k += 2;
  }
  return out;
}

std::optional<Refusal> checkTarget(std::string_view target) {
  const auto q = target.find('?');
  const auto clean = [](const std::string& s) {
    return isValidUtf8(s) && std::none_of(s.begin(), s.end(), [](char c) {
             const auto u = static_cast<unsigned char>(c);
             return u < 0x20 || u == 0x7f;
           });
  };
  const auto path = percentDecode(target.substr(0, q));
  if (!path || !clean(*path))
    return Refusal{
        400, "the path is not valid UTF-8 text after percent-decoding (got \"" + quote(target.substr(0, q)) + "\")",
        "path"};
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const auto eq = pair.find('=');
    const auto key = percentDecode(pair.substr(0, eq));
    const std::string key_text = key && clean(*key) ? *key : quote(pair.substr(0, eq));
    if (!key || !clean(*key))
      return Refusal{400, "a query parameter's name is not valid UTF-8 text (got \"" + key_text + "\")", "query"};
    const auto value =
        eq == std::string_view::npos ? std::optional<std::string>("") : percentDecode(pair.substr(eq + 1));
    if (!value || !clean(*value))
      return Refusal{
          400, key_text + ": not valid UTF-8 text after percent-decoding (got \"" + quote(pair.substr(eq + 1)) + "\")",
          key_text};
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
  }
  return std::nullopt;
}

bool ChunkedDecoder::feed(std::string& in, std::string& body, Refusal& refusal) {
  while (true) {
    if (m_part == Part::Data) {
      const std::size_t take = std::min(m_left, in.size());
      body.append(in, 0, take);
      in.erase(0, take);
      m_left -= take;
      if (m_left > 0) return false;
      m_part = Part::DataEnd;
    }
    const auto eol = in.find("\r\n");
    if (eol == std::string::npos) {
      if (in.size() > 4096) refuse(refusal, 400, "chunked body: a size or trailer line longer than 4096 bytes");
      return false;
    }
    const std::string line = in.substr(0, eol);
    in.erase(0, eol + 2);
    if (m_part == Part::DataEnd) {
      if (!line.empty()) return refuse(refusal, 400, "chunked body: a chunk's data is not followed by CRLF");
      m_part = Part::Size;
    } else if (m_part == Part::Trailer) {
      if (line.empty()) return true;
    } else {
      const std::string_view size = trim(std::string_view(line).substr(0, line.find(';')));
      std::size_t n = 0;
      const auto [end, ec] = std::from_chars(size.data(), size.data() + size.size(), n, 16);
      if (size.empty() || ec != std::errc() || end != size.data() + size.size())
        return refuse(refusal, 400, "chunked body: a chunk size is not hexadecimal (got \"" + quote(line) + "\")");
      if (n > m_max - std::min(m_max, body.size()))
        return refuse(refusal, 413, "the request body is larger than " + std::to_string(m_max) + " bytes");
      m_left = n;
      m_part = n == 0 ? Part::Trailer : Part::Data;
    }
  }
}

}  // namespace poreflow::api
