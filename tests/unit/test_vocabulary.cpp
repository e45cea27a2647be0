// The study's vocabulary has one source each: the job states are queue::kJobStates, the axes
// engine::experiment::kStudyAxes (their defaults read from the job schema). What must spell them
// again, because it is SQL or a document (the jobs table's CHECK, the sweep schema's grid, the
// OpenAPI document), is held to those lists here, so that a state or an axis added to one place
// fails this test until it is added to the others.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/api/SweepRequest.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"

using namespace poreflow;
using json = nlohmann::json;

namespace {
std::string source(const std::string& path) {
  std::ifstream in(std::string(POREFLOW_SOURCE_DIR) + "/" + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> jobStates() { return {std::begin(queue::kJobStates), std::end(queue::kJobStates)}; }
std::vector<std::string> axes() {
  return {std::begin(engine::experiment::kStudyAxes), std::end(engine::experiment::kStudyAxes)};
}

/// The names of every "enum: [a, b, c]" in `text` that `line` matches.
std::vector<std::vector<std::string>> enumsOn(const std::string& text, const std::regex& line) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, line) || !std::regex_search(l, m, std::regex(R"(enum: \[([^\]]*)\])"))) continue;
    std::vector<std::string> names;
    std::istringstream items(m[1].str());
    for (std::string item; std::getline(items, item, ',');)
      names.push_back(std::regex_replace(item, std::regex(R"(^\s+|\s+$)"), ""));
    out.push_back(names);
  }
  return out;
}
}  // namespace

TEST(Vocabulary, TheJobsTableChecksTheQueuesStates) {
  const auto dir = std::filesystem::temp_directory_path() / ("poreflow-vocabulary-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    store::Database db((dir / "s.sqlite").string(), store::Database::Mode::ReadWrite);
    store::migrate(db);
    auto sql = db.prepare("SELECT sql FROM sqlite_master WHERE name = 'jobs'");
    ASSERT_TRUE(sql.step());
    std::smatch m;
    const std::string table = sql.getText(0);
    ASSERT_TRUE(std::regex_search(table, m, std::regex(R"(state\s+TEXT\s+NOT NULL CHECK \(state IN \(([^)]*)\)\))")));
    std::vector<std::string> checked;
    const std::string list = m[1].str();
    const std::regex quoted("'([a-z]+)'");
    for (std::sregex_iterator it(list.begin(), list.end(), quoted), end; it != end; ++it)
      checked.push_back((*it)[1].str());
    EXPECT_EQ(checked, jobStates());
  }
  std::filesystem::remove_all(dir);
}

TEST(Vocabulary, TheDocumentsSpellTheStatesAndAxesAsTheCodeDoes) {
  const std::string openapi = source("schema/openapi.yaml");
  const auto state_enums = enumsOn(openapi, std::regex(R"(\bstate\b)"));
  ASSERT_EQ(state_enums.size(), 2u);  // the Job's state and GET /jobs?state=
  for (const auto& e : state_enums) EXPECT_EQ(e, jobStates());
  const auto axis_enums = enumsOn(openapi, std::regex(R"(name: [xy],)"));
  ASSERT_EQ(axis_enums.size(), 2u);
  for (const auto& e : axis_enums) EXPECT_EQ(e, axes());

  std::vector<std::string> grid;
  const json sweep = json::parse(api::sweepSchemaText());
  for (const auto& [axis, s] : sweep["properties"]["grid"]["properties"].items()) grid.push_back(axis);
  std::vector<std::string> sorted = axes();
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(grid, sorted);  // nlohmann's objects are sorted by key
}

TEST(Vocabulary, AxisDefaultsAreTheJobSchemas) {
  const json schema = json::parse(engine::experiment::jobSchemaText());
  for (const char* axis : engine::experiment::kStudyAxes) {
    const json& p = schema["properties"][axis];
    ASSERT_TRUE(p.is_object()) << axis << " is a field of the job spec";
    EXPECT_EQ(engine::experiment::studyAxisDefault(axis),
              p.contains("default") ? std::optional<double>(p["default"].get<double>()) : std::nullopt)
        << axis;
  }
}
