// Statement, private to db/: one of a Store's cached prepared statements in use, bound on the
// way in, reset and unbound on the way out, with the typed reads of its rows; and Store::Query,
// the one way every part of the Store prepares, binds and steps a statement.
#ifndef QWR_DB_STATEMENT_H_
#define QWR_DB_STATEMENT_H_

#include <fmt/format.h>
#include <sqlite3.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "db/store.h"

namespace qwr::db {

class Statement {
 public:
  Statement(const Store& store, sqlite3_stmt* stmt, const std::string& sql)
      : store_(&store), stmt_(stmt), sql_(&sql) {}
  Statement(Statement&& other) noexcept
      : store_(other.store_), stmt_(std::exchange(other.stmt_, nullptr)), sql_(other.sql_) {}
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& operator=(Statement&&) = delete;
  ~Statement() {
    if (stmt_ == nullptr) return;
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  // binds parameter ?i; an unset optional binds NULL
  Statement& Bind(int i, std::string_view v) {
    return Check(
        sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Statement& Bind(int i, const std::string& v) { return Bind(i, std::string_view(v)); }
  Statement& Bind(int i, const char* v) { return Bind(i, std::string_view(v)); }
  Statement& Bind(int i, int64_t v) { return Check(sqlite3_bind_int64(stmt_, i, v)); }
  Statement& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Statement& Bind(int i, double v) { return Check(sqlite3_bind_double(stmt_, i, v)); }
  template <class T>
  Statement& Bind(int i, const std::optional<T>& v) {
    if (!v) return Check(sqlite3_bind_null(stmt_, i));
    return Bind(i, *v);
  }

  // true while a row is available
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    store_->Fail(fmt::format("{} (in: {})", sqlite3_errmsg(store_->db_), *sql_));
  }
  // runs a statement that returns no rows; the number of rows it changed
  int Run() {
    while (Step()) {
    }
    return sqlite3_changes(store_->db_);
  }
  // every row, each as `read` makes it of this statement
  template <class Read>
  auto Rows(Read read) {
    std::vector<std::invoke_result_t<Read&, Statement&>> out;
    while (Step()) out.push_back(read(*this));
    return out;
  }
  // the first row as `read` makes it, if there is one
  template <class Read>
  auto First(Read read) -> std::optional<std::invoke_result_t<Read&, Statement&>> {
    if (!Step()) return std::nullopt;
    return read(*this);
  }

  int64_t Int(int col) { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) { return sqlite3_column_double(stmt_, col); }
  bool IsNull(int col) { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  bool IsReal(int col) { return sqlite3_column_type(stmt_, col) == SQLITE_FLOAT; }
  bool IsText(int col) { return sqlite3_column_type(stmt_, col) == SQLITE_TEXT; }
  // SQLite stores NaN as NULL: read it back as NaN
  double RealOrNan(int col) {
    return IsNull(col) ? std::numeric_limits<double>::quiet_NaN() : Real(col);
  }
  std::string Text(int col) {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    const int n = sqlite3_column_bytes(stmt_, col);
    return p ? std::string(p, n) : std::string();
  }
  int Columns() { return sqlite3_column_count(stmt_); }
  std::string ColumnName(int col) { return sqlite3_column_name(stmt_, col); }

 private:
  Statement& Check(int rc) {
    if (rc != SQLITE_OK) {
      store_->Fail(fmt::format("{} (binding: {})", sqlite3_errmsg(store_->db_), *sql_));
    }
    return *this;
  }

  const Store* store_;
  sqlite3_stmt* stmt_;
  const std::string* sql_;  // the cache's key: lives as long as the statement
};

template <class... Args>
Statement Store::Query(const std::string& sql, const Args&... args) {
  Statement s = Prepare(sql);
  [[maybe_unused]] int i = 0;
  (s.Bind(++i, args), ...);
  return s;
}

}  // namespace qwr::db

#endif  // QWR_DB_STATEMENT_H_
