// Processes and hosts: the name of this host, whether a pid still runs here, and the names of
// temporary files that say which host and process wrote them.
#ifndef QWR_CORE_PROCESS_H_
#define QWR_CORE_PROCESS_H_

#include <cstdint>
#include <string>

namespace qwr::core {

// This machine's host name ("localhost" if it has none).
std::string HostName();

// True if `pid` names no live process on this host: none at all, or a zombie (exited, not yet
// reaped by its parent) or a dead task.
bool ProcessIsGone(int64_t pid);

// "<path>.tmp.<host>.<pid>": the temporary name this process writes `path` under. Folders may be
// shared by several hosts (a cluster's checkpoint folder), so the host is part of the name.
std::string TempPathFor(const std::string& path);

// Removes the temporary files of `path` (TempPathFor names) left by dead processes of this host;
// those of live processes and of other hosts are kept. Returns how many were removed.
int RemoveStaleTemps(const std::string& path);

}  // namespace qwr::core

#endif  // QWR_CORE_PROCESS_H_
