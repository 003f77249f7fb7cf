// Store, the connection: open (a read-only open of a WAL file in a folder it cannot write, the
// switch to WAL), schema checks and forward migrations, the statement cache, errors,
// integrity check and table counts, transactions.
#include "db/store.h"

#include <fmt/format.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>
#include <utility>

#include "core/error.h"
#include "db/schema.h"
#include "db/statement.h"

namespace qwr::db {
namespace {

using core::RuntimeError;

double RealTimeNow() {
  using std::chrono::duration;
  using std::chrono::system_clock;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

// the URI that opens `path` as immutable: read-only, with no locks and no -shm file
std::string ImmutableUri(const std::string& path) {
  std::string uri = "file:";
  for (const char c : std::filesystem::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#') {
      uri += fmt::format("%{:02X}", static_cast<unsigned char>(c));
    } else {
      uri += c;
    }
  }
  return uri + "?immutable=1";
}

}  // namespace

Store::Store(std::string path, StoreOptions options)
    : path_(std::move(path)), options_(std::move(options)) {}

Store::Store(Store&& other) noexcept
    : path_(std::move(other.path_)),
      options_(std::move(other.options_)),
      schema_(other.schema_),
      db_(std::exchange(other.db_, nullptr)),
      cache_(std::move(other.cache_)) {
  other.cache_.clear();
}

Store& Store::operator=(Store&& other) noexcept {
  std::swap(path_, other.path_);
  std::swap(options_, other.options_);
  std::swap(schema_, other.schema_);
  std::swap(db_, other.db_);
  std::swap(cache_, other.cache_);
  return *this;
}

Store::~Store() {
  for (auto& [sql, stmt] : cache_) sqlite3_finalize(stmt);
  cache_.clear();
  if (db_ != nullptr) sqlite3_close_v2(db_);
  db_ = nullptr;
}

void Store::Fail(const std::string& what) const {
  if (db_ != nullptr && (sqlite3_errcode(db_) & 0xff) == SQLITE_FULL) {
    const std::filesystem::path p(path_);
    throw RuntimeError(fmt::format(
        "database {}: the file system holding it ({}) is full; free space there and run the "
        "command again (what failed: {})",
        path_, p.has_parent_path() ? p.parent_path().string() : ".", what));
  }
  throw RuntimeError(fmt::format("database {}: {}", path_, what));
}

void Store::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    Fail(msg);
  }
}

Statement Store::Prepare(const std::string& sql) {
  auto it = cache_.find(sql);
  if (it == cache_.end()) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()),
                           SQLITE_PREPARE_PERSISTENT, &stmt, nullptr) != SQLITE_OK) {
      Fail(fmt::format("{} (preparing: {})", sqlite3_errmsg(db_), sql));
    }
    it = cache_.emplace(sql, stmt).first;
  }
  return Statement(*this, it->second, it->first);
}

double Store::Now() const { return options_.clock ? options_.clock() : RealTimeNow(); }

Store Store::Open(const std::string& path, StoreOptions options) {
  if (path.empty()) throw core::UsageError("the database path is empty (pass --db FILE)");
  Store store(path, std::move(options));
  if (store.options_.read_only) store.options_.create_if_missing = false;
  if (!store.options_.create_if_missing && !std::filesystem::exists(path)) {
    store.Fail("no such file");
  }
  if (std::filesystem::is_directory(path)) store.Fail("is a folder, not a database file");
  // a FIFO, socket or device would hang or fail inside SQLite: only regular files (or a link to
  // one) are databases
  if (std::filesystem::exists(path) && !std::filesystem::is_regular_file(path)) {
    store.Fail("is not a regular file (a FIFO, socket or device), so not a database file");
  }
  const int flags =
      store.options_.read_only
          ? SQLITE_OPEN_READONLY
          : SQLITE_OPEN_READWRITE | (store.options_.create_if_missing ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &store.db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = store.db_ ? sqlite3_errmsg(store.db_) : sqlite3_errstr(rc);
    store.Fail(fmt::format("cannot open: {}", msg));
  }
  sqlite3_extended_result_codes(store.db_, 1);
  sqlite3_busy_timeout(store.db_, static_cast<int>(store.options_.busy_timeout_seconds * 1000));
  // the first read tells a database from any other file
  {
    int version_rc = sqlite3_exec(store.db_, "PRAGMA user_version", nullptr, nullptr, nullptr);
    // a WAL database in a folder this process cannot write, without its -shm file: SQLite can
    // only read it as immutable (nobody can be writing it: nobody could create the -shm either),
    // which ignores the -wal file: with writes in it, refused rather than read stale
    const std::string folder =
        std::filesystem::path(std::filesystem::absolute(path)).parent_path().string();
    if (version_rc != SQLITE_OK && store.options_.read_only &&
        ::access(folder.c_str(), W_OK) != 0) {
      store.RefuseUnreadableWal(folder);
      sqlite3_close_v2(store.db_);
      store.db_ = nullptr;
      const int urc = sqlite3_open_v2(ImmutableUri(path).c_str(), &store.db_,
                                      SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
      if (urc != SQLITE_OK) store.Fail(fmt::format("cannot open: {}", sqlite3_errmsg(store.db_)));
      version_rc = sqlite3_exec(store.db_, "PRAGMA user_version", nullptr, nullptr, nullptr);
    }
    if (version_rc != SQLITE_OK) {
      store.Fail(fmt::format("not a usable qwr database ({})", sqlite3_errmsg(store.db_)));
    }
  }
  if (store.options_.read_only) {
    store.Exec("PRAGMA query_only = ON");
    store.CheckReadable();
    return store;
  }
  store.Exec("PRAGMA foreign_keys = ON");
  // the switch to WAL needs an exclusive lock and SQLite does not wait on the busy handler for
  // it: retry while another process is creating the same file, up to the busy timeout
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(store.options_.busy_timeout_seconds);
  for (;;) {
    sqlite3_stmt* mode = nullptr;
    int rc = sqlite3_prepare_v2(store.db_, "PRAGMA journal_mode = WAL", -1, &mode, nullptr);
    std::string result;
    if (rc == SQLITE_OK) {
      rc = sqlite3_step(mode);
      if (rc == SQLITE_ROW) result = reinterpret_cast<const char*>(sqlite3_column_text(mode, 0));
    }
    sqlite3_finalize(mode);
    if (rc == SQLITE_ROW && result == "wal") break;
    const int primary = rc & 0xff;
    if ((primary == SQLITE_BUSY || primary == SQLITE_LOCKED) &&
        std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    store.Fail(fmt::format("cannot switch to WAL journal mode ({})", sqlite3_errmsg(store.db_)));
  }
  store.Exec("PRAGMA synchronous = NORMAL");
  store.Migrate();
  return store;
}

void Store::RefuseUnreadableWal(const std::string& folder) const {
  std::error_code ec;
  const std::string wal = path_ + "-wal";
  const uintmax_t bytes = std::filesystem::file_size(wal, ec);
  if (ec || bytes == 0) return;
  Fail(fmt::format(
      "its write-ahead log {} ({} bytes) may hold writes that are not in the database file yet, "
      "and SQLite reads the log only through {}-shm, which it cannot create or open in {} (a "
      "folder this user cannot write); reading the file without its log would give stale "
      "numbers, so nothing was read. Make {} writable, or copy {} and {} together to a writable "
      "folder and read the copy (`sqlite3 COPY 'PRAGMA wal_checkpoint(TRUNCATE)'` folds the log "
      "into it)",
      wal, bytes, path_, folder, folder, path_, wal));
}

void Store::CheckReadable() {
  const int version = UserVersion();
  if (version > kSchemaVersion) {
    Fail(fmt::format(
        "was written by a newer qwr (schema {} > {}); use a newer qwr binary to open it", version,
        kSchemaVersion));
  }
  int tables = 0;
  for (const TableInfo& t : kTables) {
    if (t.since > version) continue;
    Statement s =
        Query("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = ?1", t.name);
    if (s.Step()) tables += static_cast<int>(s.Int(0));
  }
  const int wanted = TablesOf(version);
  if (version == 0 || tables != wanted) {
    Fail(fmt::format(
        "is not a qwr database (schema version {}, {} of the {} qwr tables); read-only commands "
        "never add them",
        version, tables, version == 0 ? TablesOf(kSchemaVersion) : wanted));
  }
  // an older schema is read as it is (a read-only command never migrates): what its missing
  // tables would hold is derived from the old columns (sweep membership) or is empty (archives)
  schema_ = version;
}

int Store::UserVersion() {
  Statement s = Query("PRAGMA user_version");
  if (!s.Step()) Fail("PRAGMA user_version returned nothing");
  return static_cast<int>(s.Int(0));
}

void Store::Migrate() {
  const auto& steps = Migrations();
  const int target = kSchemaVersion;
  if (static_cast<int>(steps.size()) != target) {
    Fail(fmt::format("this build has {} migrations for schema version {}", steps.size(), target));
  }
  auto refuse_newer = [&](int version) {
    if (version > target) {
      Fail(fmt::format(
          "was written by a newer qwr (schema {} > {}); use a newer qwr binary to open it", version,
          target));
    }
  };
  int version = UserVersion();
  refuse_newer(version);
  if (version == target) {
    schema_ = target;
    return;
  }
  // another process may migrate at the same time: decide again inside the write lock
  Transaction tx(*this);
  version = UserVersion();
  refuse_newer(version);
  for (int v = version; v < target; ++v) Exec(steps[v]);
  Exec(fmt::format("PRAGMA user_version = {}", target));
  tx.Commit();
  schema_ = target;
}

const std::vector<std::string>& Store::TableNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const TableInfo& t : kTables) names.emplace_back(t.name);
    return names;
  }();
  return kNames;
}

std::string Store::IntegrityCheck() {
  Statement s = Query("PRAGMA integrity_check");
  std::string out;
  while (s.Step()) {
    if (!out.empty()) out += '\n';
    out += s.Text(0);
  }
  return out;
}

std::map<std::string, int64_t> Store::TableCounts() {
  std::map<std::string, int64_t> out;
  for (const TableInfo& t : kTables) {
    if (t.since > schema_) continue;
    Statement s = Query(fmt::format("SELECT count(*) FROM {}", t.name));
    if (!s.Step()) Fail("count(*) returned nothing");
    out[t.name] = s.Int(0);
  }
  return out;
}

Transaction::Transaction(Store& store) : store_(store) {
  // inside an open transaction, join it
  if (sqlite3_get_autocommit(store_.db_) == 0) return;
  store_.Exec("BEGIN IMMEDIATE");
  outermost_ = true;
}

Transaction::~Transaction() {
  if (outermost_ && !done_) {
    sqlite3_exec(store_.db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::Commit() {
  if (!outermost_ || done_) return;
  store_.Exec("COMMIT");
  done_ = true;
}

}  // namespace qwr::db
