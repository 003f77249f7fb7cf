# db/: the SQLite storage layer (runs, evals, iteration stats, episodes, sweeps; merge; CSV)
add_library(qwr_db store.cc)
target_link_libraries(qwr_db PUBLIC qwr_core SQLite::SQLite3)
