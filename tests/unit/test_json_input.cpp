// The strict JSON reader (engine/io/JsonInput.hpp): what nlohmann's parser would take silently or
// crash on is refused with the problem named.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "engine/core/Error.hpp"
#include "engine/io/JsonInput.hpp"

using namespace poreflow::engine;

namespace {
std::string errorOf(const std::string& text) {
  try {
    parseJsonStrict(text, "in.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(JsonInput, AcceptsOrdinaryInput) {
  const auto j = parseJsonStrict(R"({"a": [1, 2, {"b": null}], "c": {"d": 1e300}})", "in.json");
  EXPECT_EQ(j["a"][2]["b"], nullptr);
  EXPECT_EQ(j["c"]["d"], 1e300);
  // Nesting up to the limit is fine.
  const std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_NO_THROW(parseJsonStrict(ok, "in.json"));
}

TEST(JsonInput, RefusesDeepNestingWithoutCrashing) {
  // 100,000 levels: a recursive parser or destructor would overflow the stack.
  std::string deep;
  for (int k = 0; k < 100000; ++k) deep += "{\"a\":";
  deep += "1" + std::string(100000, '}');
  EXPECT_NE(errorOf(deep).find("in.json: nested deeper than 64 levels"), std::string::npos) << errorOf(deep);
  const std::string arrays = std::string(kMaxJsonDepth + 1, '[') + std::string(kMaxJsonDepth + 1, ']');
  EXPECT_NE(errorOf(arrays).find("nested deeper"), std::string::npos);
}

TEST(JsonInput, RefusesDuplicateKeysOverflowAndMalformedText) {
  EXPECT_NE(errorOf(R"({"mu_s": 0.2, "mu_s": 0.4})").find("the key \"mu_s\" appears twice"), std::string::npos);
  EXPECT_NE(errorOf(R"({"w": {"t": 1, "t": 2}})").find("\"t\" appears twice"), std::string::npos);
  // The same key in two objects is fine.
  EXPECT_EQ(errorOf(R"([{"t": 1}, {"t": 2}])"), "");
  EXPECT_NE(errorOf(R"({"D_over_dp": 1e400})").find("in.json: malformed JSON"), std::string::npos)
      << errorOf(R"({"D_over_dp": 1e400})");
  EXPECT_NE(errorOf(R"({"D_over_dp": 4,)").find("malformed JSON at byte"), std::string::npos);
  EXPECT_NE(errorOf("").find("malformed JSON"), std::string::npos);
  EXPECT_NE(errorOf("{\"a\": NaN}").find("malformed JSON"), std::string::npos);
}

// A number too small for a double would read as 0 (a friction of 1e-400 becoming frictionless);
// it is refused by name. Zero written any way, small normal numbers, and the text of a string are not.
TEST(JsonInput, RefusesNumbersThatUnderflowToZero) {
  EXPECT_NE(errorOf(R"({"mu_s": 1e-400})").find("the number 1e-400 is too small"), std::string::npos)
      << errorOf(R"({"mu_s": 1e-400})");
  EXPECT_NE(errorOf(R"({"grid": [0.5, -2.5E-999]})").find("-2.5E-999"), std::string::npos);
  for (const char* fine : {R"({"a": 0})", R"({"a": 0.0e-400})", R"({"a": -0.0})", R"({"a": 1e-300})",
                           R"({"a": "1e-400"})", R"({"a\"1e-400": 2})", R"({"a": [10, 2e5]})"})
    EXPECT_EQ(errorOf(fine), "") << fine;
}

// A key holding a NUL is named with it escaped, so the message is not cut at the NUL.
TEST(JsonInput, ARepeatedKeyWithANulIsNamedWhole) {
  const std::string e = errorOf(R"({"a\u0000b": 1, "a\u0000b": 2})");
  EXPECT_NE(e.find(R"("a\u0000b" appears twice)"), std::string::npos) << e;
  EXPECT_EQ(e.find('\0'), std::string::npos);
}

// readJsonFile reads a regular file in one piece of its size and a pipe (no size) as a stream:
// both give the document, and a missing file is named.
TEST(JsonInput, ReadsARegularFileAndAPipe) {
  const std::string dir = ::testing::TempDir() + "poreflow_json_input_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string text = R"({"exit_times": [0.5, 1.25, 2e-3], "arrested": false})";
  std::ofstream(dir + "/in.json") << text;
  EXPECT_EQ(readJsonFile(dir + "/in.json")["exit_times"][1], 1.25);
  const std::string fifo = dir + "/pipe.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(fifo) << text; });
  const auto j = readJsonFile(fifo);
  writer.join();
  EXPECT_EQ(j["exit_times"][2], 2e-3);
  EXPECT_EQ(j["arrested"], false);
  EXPECT_NE(errorOf("").find("malformed"), std::string::npos);
  try {
    readJsonFile(dir + "/missing.json");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
