# db/: the SQLite storage layer (runs, evals, iteration stats, episodes, sweeps; merge; CSV)
add_library(qwr_db schema.cc store.cc store_csv.cc store_merge.cc store_rows.cc store_runs.cc)
target_link_libraries(qwr_db PUBLIC qwr_core SQLite::SQLite3)
