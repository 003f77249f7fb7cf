# Sweep files (TOML) → plan → local runner / Slurm backend. Never links the training code: a
# cell runs as a child `qwr` process.
add_library(qwr_sweeps spec.cc plan.cc filter.cc runner.cc child_process.cc slurm.cc)
target_link_libraries(qwr_sweeps PUBLIC qwr_core fmt::fmt PRIVATE PkgConfig::tomlplusplus)
