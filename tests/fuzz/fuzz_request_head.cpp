// libFuzzer target: a raw HTTP request as poreflowd's front reads it (orchestrator/api/
// RequestHead.hpp): the head parsed and checked, the target's path and query decoded, a chunked
// body decoded. Any bytes must end in a request or a refusal with a 4xx/5xx status and a
// message, never in a crash, a hang or an exception; a body never exceeds its limit.
#include <cstddef>
#include <cstdint>
#include <string>

#include "orchestrator/api/RequestHead.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace poreflow::api;
  constexpr std::size_t kMaxBody = 4096;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  const auto end = bytes.find("\r\n\r\n");
  if (end == std::string::npos) return 0;
  Refusal refusal;
  const auto head = parseRequestHead(std::string_view(bytes).substr(0, end), kMaxBody, refusal);
  if (!head) {
    if (refusal.status < 400 || refusal.status > 599 || refusal.message.empty()) __builtin_trap();
    return 0;
  }
  if (const auto r = checkTarget(head->target); r && (r->status != 400 || r->message.empty())) __builtin_trap();
  std::string rest = bytes.substr(end + 4), body;
  if (head->chunked) {
    ChunkedDecoder chunks(kMaxBody);
    chunks.feed(rest, body, refusal);
    if (body.size() > kMaxBody) __builtin_trap();
  } else if (head->content_length.value_or(0) > kMaxBody) {
    __builtin_trap();
  }
  if (head->normalized(body.size()).find("Transfer-Encoding") != std::string::npos) __builtin_trap();
  return 0;
}
