#pragma once
/// @file Database.hpp
/// A thin RAII wrapper of SQLite: a connection (the writer, or a read-only reader), prepared
/// statements with typed binds and columns, and transactions that roll back unless committed.
/// Errors throw StoreError with SQLite's message and the statement's text.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace poreflow::store {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& operator=(Statement&&) = delete;

  /// Binds by position (from 1); returns *this to chain.
  Statement& bind(int index, double value);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, std::string_view value);
  Statement& bind(int index, const char* value) { return bind(index, std::string_view(value)); }
  Statement& bind(int index, const std::string& value) { return bind(index, std::string_view(value)); }
  Statement& bindNull(int index);
  template <class T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bindNull(index);
  }

  /// Runs to the next row: true when there is one, false when done.
  bool step();
  /// Runs a statement that returns no rows (or whose rows are not wanted).
  void run();
  void reset();

  bool isNull(int column) const;
  double getDouble(int column) const;
  std::int64_t getInt(int column) const;
  std::string getText(int column) const;
  std::optional<double> optDouble(int column) const;
  std::optional<std::string> optText(int column) const;

 private:
  sqlite3_stmt* m_stmt = nullptr;
  sqlite3* m_db = nullptr;
};

class Database {
 public:
  enum class Mode { ReadWrite, ReadOnly };
  /// Opens (with ReadWrite: creates) the file; WAL, foreign keys on, a busy timeout, and for
  /// a reader query_only.
  Database(const std::string& path, Mode mode);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void exec(std::string_view sql);
  Statement prepare(std::string_view sql) { return Statement(m_db, sql); }
  std::int64_t lastInsertId() const;
  int changes() const;
  const std::string& path() const { return m_path; }

 private:
  sqlite3* m_db = nullptr;
  std::string m_path;
};

/// BEGIN IMMEDIATE (the write lock at once, so two writers never deadlock on an upgrade) or
/// BEGIN DEFERRED for reads; rolled back when destroyed without commit().
class Transaction {
 public:
  enum class Kind { Immediate, Deferred };
  explicit Transaction(Database& db, Kind kind = Kind::Immediate);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Database& m_db;
  bool m_open = true;
};

}  // namespace poreflow::store
