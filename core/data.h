// Where the binary's data is (the MuJoCo models, the published reference results), found at run
// time, never through a path compiled in:
//   1. $QWR_DATA_DIR, when set (the one variable; docs: README "Install");
//   2. share/qwr in the folder of the running binary's parent or of any folder above it: an
//      installed <prefix>/bin/qwr finds <prefix>/share/qwr, the build's build/bin/qwr (and its
//      tests, under build/tests/) find build/share/qwr, which the build fills.
#ifndef QWR_CORE_DATA_H_
#define QWR_CORE_DATA_H_

#include <string>
#include <string_view>
#include <vector>

namespace qwr::core {

// The environment variable that names the data folder.
inline constexpr const char* kDataDirVariable = "QWR_DATA_DIR";

// The folders looked in, in order: $QWR_DATA_DIR alone when it is set (a wrong one is an error,
// not a fallback), else <ancestor>/share/qwr for the ancestors of the binary's folder.
std::vector<std::string> DataDirs();

// The path of `relative` (e.g. "models/hopper.xml") in the first folder that has it;
// RuntimeError naming every path tried and the variable otherwise.
std::string FindData(std::string_view relative);

}  // namespace qwr::core

#endif  // QWR_CORE_DATA_H_
