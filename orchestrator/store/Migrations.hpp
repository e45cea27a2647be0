#pragma once
/// @file Migrations.hpp
/// The numbered SQL migrations of schema/migrations/, compiled in (so the daemon needs no
/// install path), applied in order and recorded in the table schema_migrations.
#include <limits>
#include <string>
#include <vector>

#include "orchestrator/store/Database.hpp"

namespace poreflow::store {

struct Migration {
  int version;       ///< the file's number: 0001_initial.sql is 1
  std::string name;  ///< the file's name
  std::string sql;
};

/// All migrations this build knows, by version (generated from schema/migrations/).
const std::vector<Migration>& knownMigrations();

/// Applies each migration newer than the database's, each with its record in one transaction.
/// A database of a newer version than this build knows is refused (StoreError naming both
/// versions) and left as it is. Returns the database's version afterwards. `up_to` stops at that
/// version (a store as an older build left it, for the tests of a migration).
int migrate(Database& db, int up_to = std::numeric_limits<int>::max());

}  // namespace poreflow::store
