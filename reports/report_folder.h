// A report folder is replaced whole, never file by file: the report is written into a new folder
// beside it, which then takes the old folder's place in one step (Linux's renameat2
// RENAME_EXCHANGE), and only then is the old one removed. Nothing of an older report survives (a
// file the new report does not write is gone with the old folder), and a kill at any point
// leaves the old report or the new one whole at OUT, plus at most a temporary folder beside it:
// OUT.qwr-new.HOST.PID (the new report being written, or after the swap the old one being
// removed) or OUT.qwr-old.HOST.PID (the old one, set aside where the file system cannot
// exchange two folders: there OUT is missing between two renames). The next report into OUT
// removes those of dead processes of this host.
//
// Which folders may be replaced (the user names OUT, and it may hold files of theirs): a missing
// one, an empty one, and a report: one holding the marker file kReportMarker (which every report
// writes) or, written before the marker existed, index.html and report.md, and nothing but what
// a report writes (regular files named *.html, *.md, *.csv, *.svg, *.webp and the marker, and
// folders holding only such files). Anything else is refused with an error naming what is in it
// (a notes.txt, a database, a .git folder); no such file is ever deleted. OUT may be a symbolic
// link to a folder: the folder it points to is replaced, the link stays.
#ifndef QWR_REPORTS_REPORT_FOLDER_H_
#define QWR_REPORTS_REPORT_FOLDER_H_

#include <functional>
#include <string>

namespace qwr::reports {

// The marker file of a report folder, and its text (fixed: a report is byte for byte the same
// whenever its database is).
inline constexpr const char* kReportMarker = ".qwr-report";
inline constexpr const char* kReportMarkerText =
    "This folder is a report written by `qwr report`. The next `qwr report --out` into it "
    "replaces the whole folder, so keep no other files here.\n";

// Writes the report folder `out` whole: `write` fills a new, empty folder (its argument; the
// marker file is already in it) beside `out`, which then replaces `out` as described above.
// Throws core::UsageError when `out` may not be replaced (a file, a folder holding files that no
// report wrote, the current folder or one holding it) and core::RuntimeError on I/O failures;
// when `write` or the swap fails, the old report is left as it was and the message says so.
//
// Test hooks (environment): QWR_TEST_KILL_REPORT=written kills this process with SIGKILL once
// every file is in the new folder, =swapped once the new folder is in place and before the old
// one is removed; QWR_TEST_REPORT_SWAP=rename swaps with two renames, as on a file system
// without RENAME_EXCHANGE.
void WriteReportFolder(const std::string& out,
                       const std::function<void(const std::string&)>& write);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_REPORT_FOLDER_H_
