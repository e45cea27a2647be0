#include "orchestrator/store/Migrations.hpp"

#include <chrono>

namespace poreflow::store {

int migrate(Database& db, int up_to) {
  db.exec(
      "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, name TEXT NOT NULL, "
      "applied_at REAL NOT NULL)");
  const auto& known = knownMigrations();
  const int newest_known = known.empty() ? 0 : known.back().version;
  Transaction check(db, Transaction::Kind::Immediate);
  Statement current = db.prepare("SELECT COALESCE(MAX(version), 0) FROM schema_migrations");
  current.step();
  int version = static_cast<int>(current.getInt(0));
  if (version > newest_known)
    throw StoreError("the database " + db.path() + " has schema version " + std::to_string(version) +
                     ", newer than this poreflowd knows (" + std::to_string(newest_known) +
                     "): run a newer poreflowd; the database is left unchanged");
  for (const Migration& m : known) {
    if (m.version <= version) continue;
    if (m.version > up_to) break;
    db.exec(m.sql);
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    db.prepare("INSERT INTO schema_migrations (version, name, applied_at) VALUES (?, ?, ?)")
        .bind(1, m.version)
        .bind(2, m.name)
        .bind(3, now)
        .run();
    version = m.version;
  }
  check.commit();
  return version;
}

}  // namespace poreflow::store
